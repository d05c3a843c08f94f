//! `ns3::InterestRegion` and the question "in which listed region is this position?".

use iodsim_core::attribute::{AttrKind, BoxValue, Vector};
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::{register_type, Handle, Object, ObjectType, Simulation};

/// Config root listing the regions of interest in creation order.
pub const INTEREST_REGION_LIST: &str = "InterestRegionList";

/// A region of interest: an axis-aligned box, inclusive on every face (IoD-Sim
/// `ns3::InterestRegion`).
#[derive(Debug, Default)]
pub struct InterestRegion {
    bounds: BoxValue,
}

impl Object for InterestRegion {}

impl ObjectType for InterestRegion {
    const NAME: &'static str = "ns3::InterestRegion";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A region of interest: a box in which peripherals can be triggered.").group("World").attr(
            "Coordinates",
            "The box [xMin, xMax, yMin, yMax, zMin, zMax].",
            AttrKind::Box,
            BoxValue::default(),
            |r| r.bounds,
            |r, b| r.bounds = b,
        )
    }
}
register_type!(InterestRegion);

impl InterestRegion {
    /// Creates a region and appends it to the `InterestRegionList`; returns it and its index.
    pub fn create(
        sim: &mut Simulation,
        bounds: BoxValue,
    ) -> Result<(Handle<InterestRegion>, usize), FactoryError> {
        let h = sim.create::<InterestRegion>()?;
        sim.get_mut::<InterestRegion>(h).expect("just created").bounds = bounds;
        let index = sim.root(INTEREST_REGION_LIST).len();
        sim.push_root(INTEREST_REGION_LIST, h);
        Ok((h, index))
    }

    /// The box.
    pub fn bounds(&self) -> BoxValue {
        self.bounds
    }

    /// Whether `p` is inside or on the boundary.
    pub fn contains(&self, p: &Vector) -> bool {
        self.bounds.contains(p)
    }

    /// How far (m) `p` is from the boundary: to the nearest face from inside, to the box from
    /// outside. A point must move at least this far to enter or leave.
    pub fn clearance(&self, p: &Vector) -> f64 {
        let b = &self.bounds;
        let axes = [(p.x, b.x_min, b.x_max), (p.y, b.y_min, b.y_max), (p.z, b.z_min, b.z_max)];
        if self.contains(p) {
            axes.iter().map(|&(v, lo, hi)| (v - lo).min(hi - v)).fold(f64::INFINITY, f64::min)
        } else {
            axes.iter().map(|&(v, lo, hi)| (lo - v).max(v - hi).max(0.0).powi(2)).sum::<f64>().sqrt()
        }
    }
}

/// Where a position is with respect to a list of region indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RegionStatus {
    /// The world has no regions at all (IoD-Sim's -2).
    NoRegions,
    /// In none of the listed regions (IoD-Sim's -1).
    Outside,
    /// In the region with this index: the first listed one that contains the position.
    Inside(usize),
}

/// The first of `indices` whose region contains `p` (IoD-Sim `IsInRegions`); with `indices`
/// `None`, all regions in order. Indices that name no region never match (callers validate them
/// when configuring).
pub fn region_status(sim: &Simulation, indices: Option<&[u32]>, p: &Vector) -> RegionStatus {
    let regions = sim.root(INTEREST_REGION_LIST);
    if regions.is_empty() {
        return RegionStatus::NoRegions;
    }
    let inside = |i: usize| {
        regions.get(i).and_then(|id| sim.get::<InterestRegion>(*id).ok()).is_some_and(|r| r.contains(p))
    };
    let found = match indices {
        Some(list) => list.iter().map(|&i| i as usize).find(|&i| inside(i)),
        None => (0..regions.len()).find(|&i| inside(i)),
    };
    found.map_or(RegionStatus::Outside, RegionStatus::Inside)
}

/// How far (m) `p` must move before [`region_status`] over the same `indices` can change: the
/// smallest clearance of the listed regions (infinite if none exists).
pub fn region_clearance(sim: &Simulation, indices: Option<&[u32]>, p: &Vector) -> f64 {
    let regions = sim.root(INTEREST_REGION_LIST);
    let clearance = |i: usize| {
        regions
            .get(i)
            .and_then(|id| sim.get::<InterestRegion>(*id).ok())
            .map_or(f64::INFINITY, |r| r.clearance(p))
    };
    match indices {
        Some(list) => list.iter().map(|&i| clearance(i as usize)).fold(f64::INFINITY, f64::min),
        None => (0..regions.len()).map(clearance).fold(f64::INFINITY, f64::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_listed_region_containing_the_point_wins() {
        let mut sim = Simulation::new();
        assert_eq!(region_status(&sim, None, &Vector::zeros()), RegionStatus::NoRegions);
        InterestRegion::create(&mut sim, BoxValue::from_array([0.0, 10.0, 0.0, 10.0, 0.0, 10.0])).unwrap();
        InterestRegion::create(&mut sim, BoxValue::from_array([5.0, 20.0, 5.0, 20.0, 0.0, 10.0])).unwrap();
        let p = Vector::new(7.0, 7.0, 10.0); // on the top face of both: inclusive
        assert_eq!(region_status(&sim, None, &p), RegionStatus::Inside(0));
        assert_eq!(region_status(&sim, Some(&[1, 0]), &p), RegionStatus::Inside(1));
        assert_eq!(region_status(&sim, Some(&[1]), &Vector::new(1.0, 1.0, 1.0)), RegionStatus::Outside);
        assert_eq!(region_status(&sim, Some(&[7]), &p), RegionStatus::Outside);
        // On both top faces: no clearance. From (1, 1, 1): 1 m inside region 0, and
        // sqrt(4² + 4²) m outside region 1.
        assert_eq!(region_clearance(&sim, None, &p), 0.0);
        let q = Vector::new(1.0, 1.0, 1.0);
        assert_eq!(region_clearance(&sim, Some(&[0]), &q), 1.0);
        assert!((region_clearance(&sim, Some(&[1]), &q) - 32f64.sqrt()).abs() < 1e-12);
        assert_eq!(region_clearance(&sim, Some(&[7]), &q), f64::INFINITY);
        let coords = sim.config().get("/InterestRegionList/1/Coordinates").unwrap();
        assert_eq!(coords[0].1.to_string(), "5.0|20.0|5.0|20.0|0.0|10.0");
    }
}

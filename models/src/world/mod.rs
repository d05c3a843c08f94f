//! The world: regions of interest and buildings, and where a node is with respect to them.
//!
//! Both live in the simulation as registered objects listed in config roots
//! (`InterestRegionList`, `BuildingList`), in creation order: a region's index in its root is the
//! number a peripheral's `RoITrigger` refers to, a building's index is its id.

mod building;
mod region;

pub use building::{
    locate, Building, BuildingType, ExternalWallsType, Location, MobilityBuildingInfo, WorldError,
    BUILDING_LIST,
};
pub use region::{region_clearance, region_status, InterestRegion, RegionStatus, INTEREST_REGION_LIST};

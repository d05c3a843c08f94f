//! Attribute values: the one dynamic representation every input form is converted into.

use crate::data_rate::DataRate;
use crate::object::ObjectId;
use crate::time::Time;
use downcast_rs::{impl_downcast, DowncastSync};
use nalgebra::Vector3;
use std::fmt;

/// A 3-D vector in metres (ns-3 `Vector`): positions, velocities, accelerations.
pub type Vector = Vector3<f64>;

/// An axis-aligned box `[x_min, x_max] × [y_min, y_max] × [z_min, z_max]` (ns-3 `Box`, IoD-Sim's
/// building boundaries and regions of interest). Containment is inclusive on every face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoxValue {
    /// Smallest x (m).
    pub x_min: f64,
    /// Largest x (m).
    pub x_max: f64,
    /// Smallest y (m).
    pub y_min: f64,
    /// Largest y (m).
    pub y_max: f64,
    /// Smallest z (m).
    pub z_min: f64,
    /// Largest z (m).
    pub z_max: f64,
}

impl BoxValue {
    /// A box from the six numbers `[x_min, x_max, y_min, y_max, z_min, z_max]`.
    pub fn from_array(v: [f64; 6]) -> BoxValue {
        BoxValue { x_min: v[0], x_max: v[1], y_min: v[2], y_max: v[3], z_min: v[4], z_max: v[5] }
    }
    /// The six numbers in IoD-Sim order.
    pub fn to_array(&self) -> [f64; 6] {
        [self.x_min, self.x_max, self.y_min, self.y_max, self.z_min, self.z_max]
    }
    /// Whether `p` lies inside or on the boundary.
    pub fn contains(&self, p: &Vector) -> bool {
        (self.x_min..=self.x_max).contains(&p.x)
            && (self.y_min..=self.y_max).contains(&p.y)
            && (self.z_min..=self.z_max).contains(&p.z)
    }
}

/// A recipe for an object: a registered type name plus attribute values already checked against
/// that type (ns-3 `ObjectFactory`, string form `"ns3::Type[A=1|B=2]"`).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectFactory {
    /// Registered name of the type to create.
    pub type_name: &'static str,
    /// Attribute values in the order given, each already valid for its attribute.
    pub values: Vec<(&'static str, AttrValue)>,
}

impl fmt::Display for ObjectFactory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.type_name)?;
        if self.values.is_empty() {
            return Ok(());
        }
        f.write_str("[")?;
        for (i, (name, value)) in self.values.iter().enumerate() {
            if i > 0 {
                f.write_str("|")?;
            }
            write!(f, "{name}={value}")?;
        }
        f.write_str("]")
    }
}

/// A model-specific attribute value (flight plans, Wi-Fi modes, ...): the escape hatch of
/// [`AttrValue`]. Its `Display` form must parse back through its [`CustomKind`].
pub trait CustomValue: DowncastSync + fmt::Debug + fmt::Display {
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn CustomValue>;
    /// Equality with another custom value (false for other types).
    fn eq_dyn(&self, other: &dyn CustomValue) -> bool;
}
impl_downcast!(sync CustomValue);

impl Clone for Box<dyn CustomValue> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Implements [`CustomValue`] for a `Clone + PartialEq + Debug + Display + Send + Sync` type.
#[macro_export]
macro_rules! impl_custom_value {
    ($t:ty) => {
        impl $crate::attribute::CustomValue for $t {
            fn clone_box(&self) -> Box<dyn $crate::attribute::CustomValue> {
                Box::new(self.clone())
            }
            fn eq_dyn(&self, other: &dyn $crate::attribute::CustomValue) -> bool {
                other.downcast_ref::<$t>().is_some_and(|o| o == self)
            }
        }
    };
}

/// The dynamic value of an attribute. Every input form (typed Rust, ns-3 string, JSON) is checked
/// against the attribute's [`AttrKind`](super::AttrKind) and converted into one of these.
#[derive(Clone, Debug)]
pub enum AttrValue {
    /// `true` / `false`.
    Bool(bool),
    /// A signed integer.
    Int(i64),
    /// An unsigned integer.
    Uint(u64),
    /// A real number.
    Double(f64),
    /// Free text.
    String(String),
    /// One variant of an enumeration, by name.
    Enum(&'static str),
    /// Simulated time.
    Time(Time),
    /// A data rate.
    DataRate(DataRate),
    /// A 3-D vector.
    Vector(Vector),
    /// An axis-aligned box.
    Box(BoxValue),
    /// A reference to another object of the simulation (or none).
    Pointer(Option<ObjectId>),
    /// An ordered list of objects of the simulation.
    ObjectVec(Vec<ObjectId>),
    /// Objects of the simulation by key (ns-3 `ObjectMapValue`: a path's index is the key).
    ObjectMap(Vec<(u64, ObjectId)>),
    /// An object recipe; for pointer attributes it means "create this and point to it".
    Factory(ObjectFactory),
    /// A random variable recipe; bound to its own RNG stream when it is set on an object.
    Random(ObjectFactory),
    /// A list of values of one kind (IoD-Sim's JSON arrays).
    List(Vec<AttrValue>),
    /// A model-specific value.
    Custom(Box<dyn CustomValue>),
}

impl PartialEq for AttrValue {
    fn eq(&self, other: &AttrValue) -> bool {
        use AttrValue::*;
        match (self, other) {
            (Bool(a), Bool(b)) => a == b,
            (Int(a), Int(b)) => a == b,
            (Uint(a), Uint(b)) => a == b,
            (Double(a), Double(b)) => a == b || a.is_nan() && b.is_nan(),
            (String(a), String(b)) => a == b,
            (Enum(a), Enum(b)) => a == b,
            (Time(a), Time(b)) => a == b,
            (DataRate(a), DataRate(b)) => a == b,
            (Vector(a), Vector(b)) => a == b,
            (Box(a), Box(b)) => a == b,
            (Pointer(a), Pointer(b)) => a == b,
            (ObjectVec(a), ObjectVec(b)) => a == b,
            (ObjectMap(a), ObjectMap(b)) => a == b,
            (Factory(a), Factory(b)) | (Random(a), Random(b)) => a == b,
            (List(a), List(b)) => a == b,
            (Custom(a), Custom(b)) => a.eq_dyn(b.as_ref()),
            _ => false,
        }
    }
}

/// The ns-3 string form, which the attribute's kind parses back to an equal value.
impl fmt::Display for AttrValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AttrValue::Bool(v) => write!(f, "{v}"),
            AttrValue::Int(v) => write!(f, "{v}"),
            AttrValue::Uint(v) => write!(f, "{v}"),
            AttrValue::Double(v) => write!(f, "{v:?}"),
            AttrValue::String(v) => f.write_str(v),
            AttrValue::Enum(v) => f.write_str(v),
            AttrValue::Time(v) => write!(f, "{v}"),
            AttrValue::DataRate(v) => write!(f, "{v}"),
            AttrValue::Vector(v) => write!(f, "{:?}:{:?}:{:?}", v.x, v.y, v.z),
            AttrValue::Box(b) => {
                let a = b.to_array();
                write!(f, "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}", a[0], a[1], a[2], a[3], a[4], a[5])
            }
            AttrValue::Pointer(None) => f.write_str("0"),
            AttrValue::Pointer(Some(id)) => write!(f, "{id}"),
            AttrValue::ObjectVec(ids) => {
                let items: Vec<String> = ids.iter().map(|i| i.to_string()).collect();
                write!(f, "{}", items.join(","))
            }
            AttrValue::ObjectMap(entries) => {
                let items: Vec<String> = entries.iter().map(|(k, i)| format!("{k}={i}")).collect();
                write!(f, "{}", items.join(","))
            }
            AttrValue::Factory(x) | AttrValue::Random(x) => write!(f, "{x}"),
            AttrValue::List(items) => {
                let items: Vec<String> = items.iter().map(|i| i.to_string()).collect();
                write!(f, "{}", items.join(","))
            }
            AttrValue::Custom(c) => write!(f, "{c}"),
        }
    }
}

impl AttrValue {
    /// A short name of the value's variant, for error messages ("a boolean", "a time", ...).
    pub fn kind_name(&self) -> &'static str {
        match self {
            AttrValue::Bool(_) => "a boolean",
            AttrValue::Int(_) => "an integer",
            AttrValue::Uint(_) => "an unsigned integer",
            AttrValue::Double(_) => "a real number",
            AttrValue::String(_) => "a string",
            AttrValue::Enum(_) => "an enumeration value",
            AttrValue::Time(_) => "a time",
            AttrValue::DataRate(_) => "a data rate",
            AttrValue::Vector(_) => "a 3-D vector",
            AttrValue::Box(_) => "a box",
            AttrValue::Pointer(_) => "an object reference",
            AttrValue::ObjectVec(_) => "a list of objects",
            AttrValue::ObjectMap(_) => "a map of objects",
            AttrValue::Factory(_) => "an object factory",
            AttrValue::Random(_) => "a random variable",
            AttrValue::List(_) => "a list",
            AttrValue::Custom(_) => "a model-specific value",
        }
    }

    /// The value as `f64` when it is any number.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            AttrValue::Double(v) => Some(v),
            AttrValue::Int(v) => Some(v as f64),
            AttrValue::Uint(v) => Some(v as f64),
            _ => None,
        }
    }
}

macro_rules! from_scalar {
    ($($t:ty => $variant:ident),* $(,)?) => {$(
        impl From<$t> for AttrValue {
            fn from(v: $t) -> AttrValue {
                AttrValue::$variant(v.into())
            }
        }
    )*};
}
from_scalar!(bool => Bool, i64 => Int, i32 => Int, u64 => Uint, u32 => Uint, f64 => Double,
    String => String, &str => String, Time => Time, DataRate => DataRate, Vector => Vector,
    BoxValue => Box);

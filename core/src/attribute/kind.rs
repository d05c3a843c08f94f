//! Attribute kinds: what an attribute accepts (its checker), and the conversion of every input
//! form into an [`AttrValue`] through one validation path.

use super::value::{AttrValue, BoxValue, CustomValue, Vector};
use crate::data_rate::DataRate;
use crate::registry::Registry;
use crate::time::Time;
use serde_json::Value as Json;
use std::fmt;

/// Physical unit of a numeric attribute, printed in listings and error messages. Numeric kinds
/// take a unit when they are declared, so a unit can never be forgotten; use
/// [`Unit::Dimensionless`] for counts and ratios.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
#[allow(missing_docs)]
pub enum Unit {
    Dimensionless,
    Meter,
    SquareMeter,
    Second,
    MeterPerSecond,
    MeterPerSecondSquared,
    Kilogram,
    Newton,
    Watt,
    Joule,
    Volt,
    Ampere,
    AmpereHour,
    Ohm,
    Hertz,
    Dbm,
    Db,
    Bit,
    Byte,
    BitPerSecond,
    Kelvin,
    Celsius,
    Radian,
    Degree,
}

impl Unit {
    /// The SI symbol, empty for dimensionless.
    pub fn symbol(self) -> &'static str {
        use Unit::*;
        match self {
            Dimensionless => "",
            Meter => "m",
            SquareMeter => "m^2",
            Second => "s",
            MeterPerSecond => "m/s",
            MeterPerSecondSquared => "m/s^2",
            Kilogram => "kg",
            Newton => "N",
            Watt => "W",
            Joule => "J",
            Volt => "V",
            Ampere => "A",
            AmpereHour => "Ah",
            Ohm => "Ohm",
            Hertz => "Hz",
            Dbm => "dBm",
            Db => "dB",
            Bit => "bit",
            Byte => "byte",
            BitPerSecond => "bit/s",
            Kelvin => "K",
            Celsius => "degC",
            Radian => "rad",
            Degree => "deg",
        }
    }
}

/// Parses and prints a model-specific value kind (the escape hatch of [`AttrKind`]).
pub trait CustomKind: Send + Sync + 'static {
    /// Short name shown in listings, e.g. `"FlightPlan"`.
    fn name(&self) -> &'static str;
    /// What is expected, for error messages, e.g. "a list of {position, interest, restTime}".
    fn expected(&self) -> String;
    /// Parses the string form (the value's `Display` output must parse back).
    fn parse_str(&self, s: &str) -> Result<Box<dyn CustomValue>, String>;
    /// Converts the JSON form the scenario files use.
    #[allow(clippy::wrong_self_convention)] // the kind reads a value; `self` is the checker
    fn from_json(&self, v: &Json) -> Result<Box<dyn CustomValue>, String>;
    /// Whether `v` is a value of this kind.
    fn accepts(&self, v: &dyn CustomValue) -> bool;
}

/// The value kind of an attribute and its constraints (ns-3's attribute checker).
#[derive(Clone)]
#[non_exhaustive]
#[allow(missing_docs)] // variant fields: bounds and unit, described on the variants
pub enum AttrKind {
    /// `true`/`false` (also `"1"`, `"0"`, `"t"`, `"f"` as ns-3 accepts).
    Bool,
    /// A signed integer in `[min, max]`.
    Int { min: i128, max: i128, unit: Unit },
    /// An unsigned integer in `[min, max]`.
    Uint { min: i128, max: i128, unit: Unit },
    /// A real number in `[min, max]`.
    Double { min: f64, max: f64, unit: Unit },
    /// Free text.
    String,
    /// One of the listed names.
    Enum(&'static [&'static str]),
    /// A time in `[min, max]`.
    Time { min: Time, max: Time },
    /// A data rate.
    DataRate,
    /// A 3-D vector, in the unit given.
    Vector(Unit),
    /// An axis-aligned box in metres.
    Box,
    /// A reference to an object of (a type derived from) the named registered type.
    Pointer(&'static str),
    /// An ordered list of objects of (types derived from) the named type; read-only in paths.
    ObjectVec(&'static str),
    /// Objects of (types derived from) the named type by key (ns-3 `ObjectMapValue`); read-only.
    ObjectMap(&'static str),
    /// An object recipe for (a type derived from) the named type.
    Factory(&'static str),
    /// A random variable: a recipe for a type derived from `ns3::RandomVariableStream`.
    Random,
    /// A list of values of the inner kind, with a minimum length.
    List { item: std::boxed::Box<AttrKind>, min_len: usize },
    /// A model-specific kind.
    Custom(&'static dyn CustomKind),
}

/// A value that does not fit its attribute's kind: what was expected, what was given.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueError {
    /// What the attribute accepts, in words.
    pub expected: String,
    /// The offending input as written.
    pub got: String,
}

impl fmt::Display for ValueError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "expected {}, got {}", self.expected, self.got)
    }
}

impl std::error::Error for ValueError {}

/// The three input forms of an attribute value; all go through [`AttrKind::accept`].
#[derive(Clone, Debug)]
pub enum AttrInput<'a> {
    /// An ns-3 string, e.g. `"100ms"`, `"DsssRate1Mbps"`, `"ns3::UniformRandomVariable[Max=2]"`.
    Str(&'a str),
    /// A JSON value as IoD-Sim scenario files write it (numbers as numbers or strings).
    Json(&'a Json),
    /// A typed Rust value.
    Value(AttrValue),
}

impl<'a> From<&'a str> for AttrInput<'a> {
    fn from(s: &'a str) -> Self {
        AttrInput::Str(s)
    }
}
impl<'a> From<&'a String> for AttrInput<'a> {
    fn from(s: &'a String) -> Self {
        AttrInput::Str(s)
    }
}
impl<'a> From<&'a Json> for AttrInput<'a> {
    fn from(v: &'a Json) -> Self {
        AttrInput::Json(v)
    }
}
impl From<AttrValue> for AttrInput<'_> {
    fn from(v: AttrValue) -> Self {
        AttrInput::Value(v)
    }
}
macro_rules! input_from_typed {
    ($($t:ty),*) => {$(
        impl From<$t> for AttrInput<'_> {
            fn from(v: $t) -> Self {
                AttrInput::Value(AttrValue::from(v))
            }
        }
    )*};
}
input_from_typed!(bool, i64, i32, u64, u32, f64, Time, DataRate, Vector, BoxValue);

impl fmt::Display for AttrInput<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AttrInput::Str(s) => write!(f, "{s:?}"),
            AttrInput::Json(v) => write!(f, "{v}"),
            AttrInput::Value(v) => write!(f, "{} {v}", v.kind_name()),
        }
    }
}

impl AttrKind {
    /// A real number with a unit and no bounds.
    pub fn double(unit: Unit) -> AttrKind {
        AttrKind::Double { min: f64::NEG_INFINITY, max: f64::INFINITY, unit }
    }
    /// A signed integer with a unit, bounded by `i64`.
    pub fn int(unit: Unit) -> AttrKind {
        AttrKind::Int { min: i64::MIN as i128, max: i64::MAX as i128, unit }
    }
    /// An unsigned integer with a unit, bounded by `u64`.
    pub fn uint(unit: Unit) -> AttrKind {
        AttrKind::Uint { min: 0, max: u64::MAX as i128, unit }
    }
    /// An unsigned integer that fits `u32`.
    pub fn uint32(unit: Unit) -> AttrKind {
        AttrKind::Uint { min: 0, max: u32::MAX as i128, unit }
    }
    /// An unsigned integer that fits `u16`.
    pub fn uint16(unit: Unit) -> AttrKind {
        AttrKind::Uint { min: 0, max: u16::MAX as i128, unit }
    }
    /// An unsigned integer that fits `u8`.
    pub fn uint8(unit: Unit) -> AttrKind {
        AttrKind::Uint { min: 0, max: u8::MAX as i128, unit }
    }
    /// Any time.
    pub fn time() -> AttrKind {
        AttrKind::Time { min: Time::from_nanos(i64::MIN), max: Time::MAX }
    }
    /// A list of `item`s (possibly empty).
    pub fn list(item: AttrKind) -> AttrKind {
        AttrKind::List { item: Box::new(item), min_len: 0 }
    }

    /// Restricts a numeric or time kind to values `>= min` (a time kind takes seconds).
    pub fn min(mut self, min: f64) -> AttrKind {
        match &mut self {
            AttrKind::Double { min: m, .. } => *m = min,
            AttrKind::Int { min: m, .. } | AttrKind::Uint { min: m, .. } => *m = min.ceil() as i128,
            AttrKind::Time { min: m, .. } => *m = Time::from_secs_f64(min),
            AttrKind::List { min_len, .. } => *min_len = min as usize,
            _ => {}
        }
        self
    }
    /// Restricts a numeric or time kind to values `<= max` (a time kind takes seconds).
    pub fn max(mut self, max: f64) -> AttrKind {
        match &mut self {
            AttrKind::Double { max: m, .. } => *m = max,
            AttrKind::Int { max: m, .. } | AttrKind::Uint { max: m, .. } => *m = max.floor() as i128,
            AttrKind::Time { max: m, .. } => *m = Time::from_secs_f64(max),
            _ => {}
        }
        self
    }
    /// Restricts a numeric kind to `[min, max]`.
    pub fn range(self, min: f64, max: f64) -> AttrKind {
        self.min(min).max(max)
    }

    /// The unit of a numeric or vector kind.
    pub fn unit(&self) -> Unit {
        match self {
            AttrKind::Int { unit, .. } | AttrKind::Uint { unit, .. } | AttrKind::Double { unit, .. } => *unit,
            AttrKind::Vector(unit) => *unit,
            AttrKind::Time { .. } => Unit::Second,
            AttrKind::DataRate => Unit::BitPerSecond,
            AttrKind::Box => Unit::Meter,
            AttrKind::List { item, .. } => item.unit(),
            _ => Unit::Dimensionless,
        }
    }

    /// Short name of the kind for listings: `double`, `uint32`, `Time`, `List<double>`, ...
    pub fn name(&self) -> String {
        match self {
            AttrKind::Bool => "bool".into(),
            AttrKind::Int { .. } => "int".into(),
            AttrKind::Uint { .. } => "uint".into(),
            AttrKind::Double { .. } => "double".into(),
            AttrKind::String => "string".into(),
            AttrKind::Enum(_) => "enum".into(),
            AttrKind::Time { .. } => "Time".into(),
            AttrKind::DataRate => "DataRate".into(),
            AttrKind::Vector(_) => "Vector".into(),
            AttrKind::Box => "Box".into(),
            AttrKind::Pointer(t) => format!("Pointer<{t}>"),
            AttrKind::ObjectVec(t) => format!("ObjectVector<{t}>"),
            AttrKind::ObjectMap(t) => format!("ObjectMap<{t}>"),
            AttrKind::Factory(t) => format!("ObjectFactory<{t}>"),
            AttrKind::Random => "RandomVariable".into(),
            AttrKind::List { item, .. } => format!("List<{}>", item.name()),
            AttrKind::Custom(c) => c.name().into(),
        }
    }

    /// What the kind accepts, in words, with range and unit: used in every value error.
    pub fn expected(&self) -> String {
        let unit = |u: Unit| {
            if u.symbol().is_empty() {
                String::new()
            } else {
                format!(" {}", u.symbol())
            }
        };
        let bounds = |min: String, max: String, lo: bool, hi: bool| match (lo, hi) {
            (false, false) => String::new(),
            (true, false) => format!(" >= {min}"),
            (false, true) => format!(" <= {max}"),
            (true, true) => format!(" in [{min}, {max}]"),
        };
        match self {
            AttrKind::Bool => "a boolean (true or false)".into(),
            AttrKind::Int { min, max, unit: u } => format!(
                "an integer{}{}",
                bounds(min.to_string(), max.to_string(), *min > i64::MIN as i128, *max < i64::MAX as i128),
                unit(*u)
            ),
            AttrKind::Uint { min, max, unit: u } => format!(
                "an unsigned integer{}{}",
                bounds(min.to_string(), max.to_string(), *min > 0, *max < u64::MAX as i128),
                unit(*u)
            ),
            AttrKind::Double { min, max, unit: u } => format!(
                "a number{}{}",
                bounds(min.to_string(), max.to_string(), min.is_finite(), max.is_finite()),
                unit(*u)
            ),
            AttrKind::String => "a string".into(),
            AttrKind::Enum(names) => format!("one of {}", names.join(", ")),
            AttrKind::Time { min, max } => format!(
                "a time such as \"100ms\" or a number of seconds{}",
                bounds(min.to_string(), max.to_string(), min.as_nanos() > i64::MIN, *max < Time::MAX)
            ),
            AttrKind::DataRate => "a data rate such as \"2Mbps\"".into(),
            AttrKind::Vector(u) => format!("a 3-D vector [x, y, z] or \"x:y:z\"{}", unit(*u)),
            AttrKind::Box => "a box [xMin, xMax, yMin, yMax, zMin, zMax] in m".into(),
            AttrKind::Pointer(t) => {
                format!("an object of type {t} (\"ns3::Type[Attr=value|...]\" or a model object)")
            }
            AttrKind::ObjectVec(t) => format!("a list of objects of type {t}"),
            AttrKind::ObjectMap(t) => format!("a map of objects of type {t} by key"),
            AttrKind::Factory(t) => {
                format!("an object factory \"ns3::Type[Attr=value|...]\" of a type derived from {t}")
            }
            AttrKind::Random => {
                "a random variable such as \"ns3::UniformRandomVariable[Min=0.0|Max=1.0]\"".into()
            }
            AttrKind::List { item, min_len } => {
                let at_least = if *min_len > 0 { format!(" of at least {min_len}") } else { String::new() };
                format!("a list{at_least} of {}", item.expected())
            }
            AttrKind::Custom(c) => c.expected(),
        }
    }

    fn error(&self, got: impl fmt::Display) -> ValueError {
        ValueError { expected: self.expected(), got: got.to_string() }
    }

    /// Converts any input form into a value of this kind and checks its constraints. This is the
    /// one validation path of the object system.
    pub fn accept(&self, input: AttrInput<'_>, reg: &Registry) -> Result<AttrValue, ValueError> {
        if let Some(result) = self.accept_recipe(&input, reg) {
            return result;
        }
        let value = match &input {
            AttrInput::Str(s) => self.parse_str(s, reg),
            AttrInput::Json(j) => self.from_json(j, reg),
            AttrInput::Value(v) => self.coerce(v.clone(), reg),
        }
        .ok_or_else(|| self.custom_error(&input).unwrap_or_else(|| self.error(&input)))?;
        self.check(&value).map_err(|()| self.error(&input))?;
        Ok(value)
    }

    /// A custom kind's own reason for rejecting a string or JSON input (which point of a flight
    /// plan is wrong, and why), kept in the error like a recipe's.
    fn custom_error(&self, input: &AttrInput<'_>) -> Option<ValueError> {
        let AttrKind::Custom(c) = self else { return None };
        let reason = match input {
            AttrInput::Str(s) => c.parse_str(s.trim()).err()?,
            AttrInput::Json(Json::String(s)) => c.parse_str(s.trim()).err()?,
            AttrInput::Json(j) => c.from_json(j).err()?,
            AttrInput::Value(_) => return None,
        };
        Some(ValueError { expected: self.expected(), got: format!("{input} ({reason})") })
    }

    /// Recipes (object factories, random variables, pointers given as factories) keep the
    /// factory's own error message, which says which type or attribute is wrong.
    fn accept_recipe(&self, input: &AttrInput<'_>, reg: &Registry) -> Option<Result<AttrValue, ValueError>> {
        let (base, random) = match self {
            AttrKind::Pointer(b) | AttrKind::Factory(b) => (*b, false),
            AttrKind::Random => (crate::random_types::BASE, true),
            _ => return None,
        };
        let parsed = match input {
            AttrInput::Str("0" | "null" | "") | AttrInput::Json(Json::Null) if !random => {
                return Some(Ok(AttrValue::Pointer(None)));
            }
            AttrInput::Str(s) => reg.parse_factory(s, base),
            AttrInput::Json(Json::String(s)) => reg.parse_factory(s, base),
            AttrInput::Json(j @ Json::Object(_)) => reg.factory_from_json(j, base),
            AttrInput::Value(AttrValue::String(s)) => reg.parse_factory(s, base),
            AttrInput::Value(AttrValue::Factory(f) | AttrValue::Random(f))
                if reg.is_subtype(f.type_name, base) =>
            {
                Ok(f.clone())
            }
            _ => return None,
        };
        let checked = parsed.map_err(|e| e.to_string()).and_then(|f| {
            if random {
                crate::random_types::validate_recipe(reg, &f)?;
                Ok(AttrValue::Random(f))
            } else {
                Ok(AttrValue::Factory(f))
            }
        });
        Some(
            checked.map_err(|reason| ValueError {
                expected: self.expected(),
                got: format!("{input} ({reason})"),
            }),
        )
    }

    /// Parses the ns-3 string form.
    fn parse_str(&self, s: &str, reg: &Registry) -> Option<AttrValue> {
        let t = s.trim();
        Some(match self {
            AttrKind::Bool => AttrValue::Bool(match t {
                "true" | "1" | "t" => true,
                "false" | "0" | "f" => false,
                _ => return None,
            }),
            AttrKind::Int { .. } => AttrValue::Int(parse_integral(t)?.try_into().ok()?),
            AttrKind::Uint { .. } => AttrValue::Uint(parse_integral(t)?.try_into().ok()?),
            AttrKind::Double { .. } => AttrValue::Double(t.parse().ok()?),
            AttrKind::String => AttrValue::String(s.to_owned()),
            AttrKind::Enum(names) => AttrValue::Enum(names.iter().find(|n| **n == t)?),
            AttrKind::Time { .. } => AttrValue::Time(Time::parse(t).ok()?),
            AttrKind::DataRate => AttrValue::DataRate(DataRate::parse(t).ok()?),
            AttrKind::Vector(_) => {
                let parts = split_numbers(t, &[':', ','])?;
                AttrValue::Vector(Vector::new(*parts.first()?, *parts.get(1)?, *parts.get(2)?))
                    .filter_len(parts.len() == 3)?
            }
            AttrKind::Box => {
                let parts = split_numbers(t, &['|', ','])?;
                AttrValue::Box(BoxValue::from_array(parts.try_into().ok()?))
            }
            AttrKind::Pointer(base) | AttrKind::Factory(base) => {
                AttrValue::Factory(reg.parse_factory(t, base).ok()?)
            }
            AttrKind::Random => AttrValue::Random(reg.parse_factory(t, crate::random_types::BASE).ok()?),
            AttrKind::ObjectVec(_) | AttrKind::ObjectMap(_) => return None,
            AttrKind::List { item, .. } => {
                if let Ok(json) = serde_json::from_str::<Json>(t) {
                    if json.is_array() {
                        return self.from_json(&json, reg);
                    }
                }
                let items: Option<Vec<AttrValue>> = if t.is_empty() {
                    Some(Vec::new())
                } else {
                    t.split(',').map(|p| item.parse_str(p, reg)).collect()
                };
                AttrValue::List(items?)
            }
            AttrKind::Custom(c) => AttrValue::Custom(c.parse_str(t).ok()?),
        })
    }

    /// Converts the JSON form (IoD-Sim §1.13): strings go through the string parser, numbers to
    /// the numeric kinds (a number for a time is seconds), arrays to vectors, boxes and lists,
    /// objects `{name, attributes}` to factories.
    #[allow(clippy::wrong_self_convention)] // the kind reads a value; `self` is the checker
    fn from_json(&self, j: &Json, reg: &Registry) -> Option<AttrValue> {
        if let Json::String(s) = j {
            return self.parse_str(s, reg);
        }
        Some(match (self, j) {
            (AttrKind::Bool, Json::Bool(b)) => AttrValue::Bool(*b),
            (
                AttrKind::Int { .. }
                | AttrKind::Uint { .. }
                | AttrKind::Double { .. }
                | AttrKind::Time { .. },
                Json::Number(n),
            ) => self.coerce(json_number(n), reg)?,
            (AttrKind::DataRate, Json::Number(n)) => AttrValue::DataRate(DataRate::from_bps(n.as_u64()?)),
            (AttrKind::Vector(_), Json::Array(a)) if a.len() == 3 => {
                let v: Option<Vec<f64>> = a.iter().map(Json::as_f64).collect();
                let v = v?;
                AttrValue::Vector(Vector::new(v[0], v[1], v[2]))
            }
            (AttrKind::Box, Json::Array(a)) if a.len() == 6 => {
                let v: Option<Vec<f64>> = a.iter().map(Json::as_f64).collect();
                AttrValue::Box(BoxValue::from_array(v?.try_into().ok()?))
            }
            (AttrKind::List { item, .. }, Json::Array(a)) => {
                AttrValue::List(a.iter().map(|e| item.from_json(e, reg)).collect::<Option<_>>()?)
            }
            (AttrKind::Pointer(base) | AttrKind::Factory(base), Json::Object(_)) => {
                AttrValue::Factory(reg.factory_from_json(j, base).ok()?)
            }
            (AttrKind::Random, Json::Object(_)) => {
                AttrValue::Random(reg.factory_from_json(j, crate::random_types::BASE).ok()?)
            }
            (AttrKind::Custom(c), _) => AttrValue::Custom(c.from_json(j).ok()?),
            _ => return None,
        })
    }

    /// Converts a typed value to this kind where the conversion loses nothing (an integral real
    /// to an integer, a number of seconds to a time, a string through the string parser).
    fn coerce(&self, v: AttrValue, reg: &Registry) -> Option<AttrValue> {
        use AttrValue as V;
        Some(match (self, v) {
            (_, V::String(s)) if !matches!(self, AttrKind::String) => self.parse_str(&s, reg)?,
            (AttrKind::Int { .. }, V::Int(i)) => V::Int(i),
            (AttrKind::Int { .. }, V::Uint(u)) => V::Int(u.try_into().ok()?),
            (AttrKind::Int { .. }, V::Double(d)) if d.fract() == 0.0 && d.abs() < 9.2e18 => V::Int(d as i64),
            (AttrKind::Uint { .. }, V::Uint(u)) => V::Uint(u),
            (AttrKind::Uint { .. }, V::Int(i)) => V::Uint(i.try_into().ok()?),
            (AttrKind::Uint { .. }, V::Double(d)) if d.fract() == 0.0 && (0.0..1.8e19).contains(&d) => {
                V::Uint(d as u64)
            }
            (AttrKind::Double { .. }, v @ (V::Double(_) | V::Int(_) | V::Uint(_))) => V::Double(v.as_f64()?),
            (AttrKind::Time { .. }, V::Time(t)) => V::Time(t),
            (AttrKind::Time { .. }, v @ (V::Double(_) | V::Int(_) | V::Uint(_))) => {
                let secs = v.as_f64()?;
                if !secs.is_finite() || secs.abs() > 9.2e9 {
                    return None;
                }
                V::Time(Time::from_secs_f64(secs))
            }
            (AttrKind::Enum(names), V::Enum(e)) => V::Enum(names.iter().find(|n| **n == e)?),
            (AttrKind::List { item, .. }, V::List(items)) => {
                V::List(items.into_iter().map(|i| item.coerce(i, reg)).collect::<Option<_>>()?)
            }
            (AttrKind::Pointer(base), V::Factory(f)) | (AttrKind::Factory(base), V::Factory(f)) => {
                reg.is_subtype(f.type_name, base).then_some(V::Factory(f))?
            }
            (AttrKind::Random, V::Random(f)) => V::Random(f),
            (AttrKind::Custom(c), V::Custom(x)) => c.accepts(x.as_ref()).then_some(V::Custom(x))?,
            (kind, v) if kind.same_variant(&v) => v,
            _ => return None,
        })
    }

    fn same_variant(&self, v: &AttrValue) -> bool {
        matches!(
            (self, v),
            (AttrKind::Bool, AttrValue::Bool(_))
                | (AttrKind::String, AttrValue::String(_))
                | (AttrKind::DataRate, AttrValue::DataRate(_))
                | (AttrKind::Vector(_), AttrValue::Vector(_))
                | (AttrKind::Box, AttrValue::Box(_))
                | (AttrKind::Pointer(_), AttrValue::Pointer(_))
                | (AttrKind::ObjectVec(_), AttrValue::ObjectVec(_))
                | (AttrKind::ObjectMap(_), AttrValue::ObjectMap(_))
        )
    }

    /// Checks range and length constraints of an already converted value.
    fn check(&self, v: &AttrValue) -> Result<(), ()> {
        let ok = match (self, v) {
            (AttrKind::Int { min, max, .. }, AttrValue::Int(i)) => (*min..=*max).contains(&(*i as i128)),
            (AttrKind::Uint { min, max, .. }, AttrValue::Uint(u)) => (*min..=*max).contains(&(*u as i128)),
            (AttrKind::Double { min, max, .. }, AttrValue::Double(d)) => {
                (*min..=*max).contains(d) || d.is_nan() && min.is_infinite() && max.is_infinite()
            }
            (AttrKind::Time { min, max }, AttrValue::Time(t)) => (*min..=*max).contains(t),
            (AttrKind::List { item, min_len }, AttrValue::List(items)) => {
                items.len() >= *min_len && items.iter().all(|i| item.check(i).is_ok())
            }
            _ => true,
        };
        if ok {
            Ok(())
        } else {
            Err(())
        }
    }
}

trait FilterLen: Sized {
    fn filter_len(self, ok: bool) -> Option<Self> {
        ok.then_some(self)
    }
}
impl FilterLen for AttrValue {}

/// An integer written as an integer or as an integral real (`"1337"`, `"5000.0"`, `"2.4e9"`).
fn parse_integral(s: &str) -> Option<i128> {
    if let Ok(i) = s.parse::<i128>() {
        return Some(i);
    }
    let d: f64 = s.parse().ok()?;
    (d.fract() == 0.0 && d.abs() < 1.8e19).then_some(d as i128)
}

fn split_numbers(s: &str, separators: &[char]) -> Option<Vec<f64>> {
    let sep = separators.iter().find(|c| s.contains(**c)).copied().unwrap_or(separators[0]);
    s.trim_matches(|c| c == '[' || c == ']').split(sep).map(|p| p.trim().parse().ok()).collect()
}

fn json_number(n: &serde_json::Number) -> AttrValue {
    if let Some(u) = n.as_u64() {
        AttrValue::Uint(u)
    } else if let Some(i) = n.as_i64() {
        AttrValue::Int(i)
    } else {
        AttrValue::Double(n.as_f64().unwrap_or(f64::NAN))
    }
}

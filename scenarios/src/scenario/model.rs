//! IoD-Sim model objects `{"name": ..., "attributes": [{"name": ..., "value": ...}]}` into checked
//! object factories, with an error at the exact JSON pointer of each bad name or value.

use super::diagnostics::{show, Diagnostics};
use iodsim_core::attribute::{AttrInput, ObjectFactory};
use iodsim_core::registry::{FactoryError, Registry};
use iodsim_core::suggest;
use serde_json::Value;

/// The model families iodsim does not have yet, by name pattern, with the capability that
/// brings them; a scenario naming one gets "not supported yet" instead of "unknown type".
const PLANNED: &[(&str, &str)] = &[
    ("MinstrelHt", "Minstrel-HT rate control"),
    ("SpectrumWifi", "the spectrum Wi-Fi PHY"),
    ("Lte", "LTE"),
    ("Epc", "LTE"),
    ("Spectrum", "spectrum channels (LTE)"),
    ("RandomUdpApplication", "ns3::RandomUdpApplication (the reference's cannot run either)"),
    ("Antenna", "radio antennas"),
    ("Irs", "intelligent reflecting surfaces (out of scope)"),
];

/// Why a name is not a registered type: a planned capability, or a misspelling.
pub fn unknown_type_message(reg: &Registry, name: &str) -> String {
    if let Some((_, what)) = PLANNED.iter().find(|(pattern, _)| name.contains(pattern)) {
        return format!("model {name:?} is not supported yet: iodsim does not model {what} yet");
    }
    let names: Vec<&str> = reg.types().map(|t| t.name).collect();
    format!("unknown model {name:?}{}", suggest::did_you_mean(suggest::nearest(name, names.iter().copied())))
}

/// Converts the model object at `pointer` into a factory of a type derived from `base`.
/// Every problem is recorded (each attribute separately); `None` if there was any.
pub fn factory(
    d: &mut Diagnostics,
    reg: &Registry,
    v: &Value,
    pointer: &str,
    base: &str,
) -> Option<ObjectFactory> {
    if !v.is_object() {
        d.error(
            pointer,
            format!("expected a model object {{\"name\": ..., \"attributes\": [...]}}, got {}", show(v)),
        );
        return None;
    }
    let name = d.string(v, pointer, "name", true)?;
    let Ok(t) = reg.get(name) else {
        d.error(format!("{pointer}/name"), unknown_type_message(reg, name));
        return None;
    };
    if !reg.is_subtype(t.name, base) {
        d.error(format!("{pointer}/name"), format!("{name} is not a {base}"));
        return None;
    }
    if !t.is_creatable() {
        d.error(
            format!("{pointer}/name"),
            format!("{name} is abstract; name a concrete type derived from it"),
        );
        return None;
    }
    let before = d.items().len();
    let mut values = Vec::new();
    for (i, a) in d.array(v, pointer, "attributes", false).iter().enumerate() {
        let at = format!("{pointer}/attributes/{i}");
        let Some(attr_name) = d.string(a, &at, "name", true) else { continue };
        let Some(value) = d.member(a, &at, "value", true) else { continue };
        match reg.settable_attribute(t, attr_name) {
            Ok(attr) => match attr.kind.accept(AttrInput::Json(value), reg) {
                Ok(v) => values.push((attr.name, v)),
                Err(e) => {
                    d.error(format!("{at}/value"), format!("attribute {} of {}: {e}", attr.name, t.name))
                }
            },
            Err(FactoryError::UnknownAttribute { suggestion, available, .. }) => d.error(
                format!("{at}/name"),
                format!(
                    "{} has no attribute {attr_name:?}{} (it has: {})",
                    t.name,
                    suggest::did_you_mean(suggestion),
                    available.join(", ")
                ),
            ),
            Err(e) => d.error(format!("{at}/name"), e.to_string()),
        }
    }
    (d.items().len() == before).then_some(ObjectFactory { type_name: t.name, values })
}

#[cfg(test)]
mod tests {
    use super::*;
    use iodsim_core::ObjectType;

    #[test]
    fn planned_families_are_named_and_misspellings_get_a_suggestion() {
        // The models' types are linked in through the crate's use of them.
        let _ = iodsim_models::applications::TcpStorageClientApplication::NAME;
        let reg = iodsim_core::registry::registry();
        let lte = unknown_type_message(reg, "ns3::LteUeNetDevice");
        assert!(lte.contains("not supported yet") && lte.contains("LTE"), "{lte}");
        let ht = unknown_type_message(reg, "ns3::MinstrelHtWifiManager");
        assert!(ht.contains("Minstrel-HT"), "{ht}");
        // Modelled families get the nearest registered name, not "not supported".
        let tcp = unknown_type_message(reg, "ns3::TcpStorgeClientApplication");
        assert!(tcp.contains("did you mean \"ns3::TcpStorageClientApplication\""), "{tcp}");
        let minstrel = unknown_type_message(reg, "ns3::MinstrelWifiManagr");
        assert!(minstrel.contains("did you mean \"ns3::MinstrelWifiManager\""), "{minstrel}");
    }
}

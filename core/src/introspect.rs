//! Listings of every registered type: attributes (kind, unit, default, flags, help) and trace
//! sources (argument types, help), as text, JSON or Markdown. Sorted and stable, so the
//! Markdown listing in `docs/` can be checked for staleness by a test.

use crate::attribute::AttrKind;
use crate::registry::{Registry, TypeInfo};
use serde::Serialize;
use std::fmt::Write;

/// All registered types.
#[derive(Debug, Serialize)]
pub struct Listing {
    /// Types sorted by name.
    pub types: Vec<TypeListing>,
    /// Global values.
    #[serde(rename = "globalValues")]
    pub globals: Vec<GlobalListing>,
}

/// One type.
#[derive(Debug, Serialize)]
pub struct TypeListing {
    /// Registered name.
    pub name: &'static str,
    /// Parent (`ns3::Object` at the root).
    pub parent: &'static str,
    /// Group.
    pub group: &'static str,
    /// What it models.
    pub help: &'static str,
    /// `"concrete"`, `"abstract"` or `"interface"`.
    pub kind: &'static str,
    /// Deprecated names.
    pub aliases: Vec<&'static str>,
    /// Every attribute, own ones first, then inherited ones.
    pub attributes: Vec<AttributeListing>,
    /// Every trace source, own ones first.
    #[serde(rename = "traceSources")]
    pub trace_sources: Vec<TraceListing>,
}

/// One attribute.
#[derive(Debug, Serialize)]
pub struct AttributeListing {
    /// Name.
    pub name: &'static str,
    /// Kind name (`double`, `Time`, `Pointer<ns3::Node>`).
    pub kind: String,
    /// Unit symbol, empty when dimensionless.
    pub unit: &'static str,
    /// What values are accepted.
    pub accepts: String,
    /// Initial value in string form, empty for read-only ones.
    pub default: String,
    /// `R`, `W`, `C` letters.
    pub flags: String,
    /// Meaning.
    pub help: &'static str,
    /// Declaring type.
    #[serde(rename = "declaredBy")]
    pub declared_by: &'static str,
}

/// One trace source.
#[derive(Debug, Serialize)]
pub struct TraceListing {
    /// Name.
    pub name: &'static str,
    /// Argument types.
    pub signature: &'static str,
    /// Meaning.
    pub help: &'static str,
    /// Declaring type.
    #[serde(rename = "declaredBy")]
    pub declared_by: &'static str,
}

/// One global value.
#[derive(Debug, Serialize)]
pub struct GlobalListing {
    /// Name.
    pub name: &'static str,
    /// Default.
    pub default: &'static str,
    /// Meaning.
    pub help: &'static str,
}

/// The listing of a registry.
pub fn listing(reg: &Registry) -> Listing {
    Listing {
        types: reg.types().map(|t| type_listing(reg, t)).collect(),
        globals: crate::sim::global_infos()
            .into_iter()
            .map(|g| GlobalListing { name: g.name, default: g.default, help: g.help })
            .collect(),
    }
}

fn type_listing(reg: &Registry, t: &TypeInfo) -> TypeListing {
    TypeListing {
        name: t.name,
        parent: t.parent.unwrap_or("ns3::Object"),
        group: t.group,
        help: t.help,
        kind: if t.is_interface {
            "interface"
        } else if t.is_creatable() {
            "concrete"
        } else {
            "abstract"
        },
        aliases: t.aliases.clone(),
        attributes: reg
            .all_attributes(t)
            .map(|a| AttributeListing {
                name: a.name,
                kind: a.kind.name(),
                unit: a.kind.unit().symbol(),
                accepts: a.kind.expected(),
                default: if a.has_default
                    && !matches!(a.kind, AttrKind::ObjectVec(_) | AttrKind::ObjectMap(_))
                {
                    a.default.to_string()
                } else {
                    String::new()
                },
                flags: a.flags.letters(),
                help: a.help,
                declared_by: a.declared_by,
            })
            .collect(),
        trace_sources: reg
            .all_traces(t)
            .map(|tr| TraceListing {
                name: tr.name,
                signature: tr.signature,
                help: tr.help,
                declared_by: tr.declared_by,
            })
            .collect(),
    }
}

/// Plain text for a terminal.
pub fn to_text(l: &Listing) -> String {
    let mut out = String::new();
    for t in &l.types {
        let _ = writeln!(
            out,
            "{} ({}, parent {}, group {})",
            t.name,
            t.kind,
            t.parent,
            if t.group.is_empty() { "-" } else { t.group }
        );
        let _ = writeln!(out, "  {}", t.help);
        if !t.aliases.is_empty() {
            let _ = writeln!(out, "  deprecated names: {}", t.aliases.join(", "));
        }
        for a in &t.attributes {
            let unit = if a.unit.is_empty() { String::new() } else { format!(" [{}]", a.unit) };
            let default = if a.default.is_empty() { String::new() } else { format!(" = {}", a.default) };
            let _ =
                writeln!(out, "  attr  {} : {}{}{} ({}) {}", a.name, a.kind, unit, default, a.flags, a.help);
        }
        for tr in &t.trace_sources {
            let _ = writeln!(out, "  trace {} ({}) {}", tr.name, tr.signature, tr.help);
        }
        out.push('\n');
    }
    let _ = writeln!(out, "Global values");
    for g in &l.globals {
        let _ = writeln!(out, "  {} = {} : {}", g.name, g.default, g.help);
    }
    out
}

/// The Markdown reference kept in `docs/types.md`.
pub fn to_markdown(l: &Listing) -> String {
    let esc = |s: &str| s.replace('|', "\\|");
    let mut out = String::from(
        "# Registered types\n\nGenerated by `iodsim introspect --format markdown`; do not edit (a test checks it is current).\n\n",
    );
    for t in &l.types {
        let _ = writeln!(out, "## `{}`\n", t.name);
        let _ = writeln!(out, "{}\n", t.help);
        let _ = writeln!(
            out,
            "- parent: `{}`; group: {}; {}",
            t.parent,
            if t.group.is_empty() { "-" } else { t.group },
            t.kind
        );
        if !t.aliases.is_empty() {
            let _ = writeln!(out, "- deprecated names: `{}`", t.aliases.join("`, `"));
        }
        out.push('\n');
        if !t.attributes.is_empty() {
            out.push_str("| attribute | kind | unit | default | flags | declared by | help |\n|---|---|---|---|---|---|---|\n");
            for a in &t.attributes {
                let _ = writeln!(
                    out,
                    "| `{}` | {} | {} | {} | {} | `{}` | {} |",
                    a.name,
                    esc(&a.kind),
                    a.unit,
                    if a.default.is_empty() { String::new() } else { format!("`{}`", esc(&a.default)) },
                    a.flags,
                    a.declared_by,
                    esc(a.help)
                );
            }
            out.push('\n');
        }
        if !t.trace_sources.is_empty() {
            out.push_str("| trace source | arguments | declared by | help |\n|---|---|---|---|\n");
            for tr in &t.trace_sources {
                let _ = writeln!(
                    out,
                    "| `{}` | `{}` | `{}` | {} |",
                    tr.name,
                    esc(tr.signature),
                    tr.declared_by,
                    esc(tr.help)
                );
            }
            out.push('\n');
        }
    }
    out.push_str("## Global values\n\n| name | default | help |\n|---|---|---|\n");
    for g in &l.globals {
        let _ = writeln!(out, "| `{}` | `{}` | {} |", g.name, g.default, esc(g.help));
    }
    out
}

/// JSON (`{"types": [...], "globalValues": [...]}`).
pub fn to_json(l: &Listing) -> String {
    serde_json::to_string_pretty(l).expect("listing serialises")
}

//! The ICD's tables (docs/PROTOCOL.md) as the dictionary says they are: each rendered table
//! sits in the document between `<!-- dictionary:NAME:begin -->` and `:end -->`, and the
//! tests compare them ([`blocks`]).

use crate::{Bit, Code, Dictionary, Field, MessageDef};

fn row(cells: &[String]) -> String {
    let mut s = String::from("|");
    for c in cells {
        s.push(' ');
        s.push_str(c);
        s.push_str(if c.is_empty() { "|" } else { " |" });
    }
    s.push('\n');
    s
}

fn table(head: &[&str], rows: impl IntoIterator<Item = Vec<String>>) -> String {
    let mut s = row(&head.iter().map(|h| (*h).to_owned()).collect::<Vec<_>>());
    s.push_str(&row(&head
        .iter()
        .map(|_| "---".to_owned())
        .collect::<Vec<_>>()));
    rows.into_iter().for_each(|r| s.push_str(&row(&r)));
    s
}

fn code(s: &str) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!("`{}`", s.replace('|', "\\|"))
    }
}

fn unit(f: &Field) -> String {
    match f.unit.as_deref() {
        None | Some("") => "—".to_owned(),
        Some(u) => u.to_owned(),
    }
}

fn title(name: &str) -> String {
    let lower = name.to_lowercase();
    let mut c = lower.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn is_float(ty: &str) -> bool {
    ty == "f32" || ty == "f64"
}

/// Section 5: type byte, name, direction, period.
pub fn message_types(d: &Dictionary) -> String {
    table(
        &["type", "name", "direction", "period"],
        d.messages.iter().map(|m| {
            vec![
                format!("`0x{:02X}`", m.type_code),
                m.name.clone(),
                m.direction.clone(),
                m.period.clone(),
            ]
        }),
    )
}

/// The layout of one message (section 6).
pub fn payload(m: &MessageDef) -> String {
    if let (Some(rep), Some(entries)) = (&m.repeat, &m.entries) {
        let fixed = m.fields.iter().map(|f| {
            vec![
                f.offset.to_string(),
                f.size.to_string(),
                f.ty.clone(),
                code(&f.name),
                f.meaning.clone(),
            ]
        });
        let each = entries.iter().map(|e| {
            vec![
                format!("{} + {} i", rep.offset + e.offset, rep.stride),
                e.size.to_string(),
                e.ty.clone(),
                format!("`{}[i]`, i = 0 … n − 1", e.name),
                e.meaning.clone(),
            ]
        });
        return table(
            &["offset", "size", "type", "field", "meaning"],
            fixed.chain(each),
        );
    }
    let wide = m.fields.iter().any(|f| f.unit.is_some());
    if !wide {
        return table(
            &["offset", "size", "type", "field", "meaning"],
            m.fields.iter().map(|f| {
                vec![
                    f.offset.to_string(),
                    f.size.to_string(),
                    f.ty.clone(),
                    code(&f.name),
                    f.meaning.clone(),
                ]
            }),
        );
    }
    table(
        &[
            "offset",
            "size",
            "type",
            "field",
            "coordinate",
            "unit",
            "meaning",
        ],
        m.fields.iter().map(|f| {
            vec![
                f.offset.to_string(),
                f.size.to_string(),
                f.ty.clone(),
                code(&f.name),
                code(f.coordinate.as_deref().unwrap_or("")),
                unit(f),
                f.meaning.clone(),
            ]
        }),
    )
}

/// The F32 and F64 variants of a message in one table (`S` = 4 or 8, `fS` = f32 or f64).
/// `None` unless both exist with the same fields.
pub fn payload_pair(f32: &MessageDef, f64: &MessageDef) -> Option<String> {
    let same = f32.fields.len() == f64.fields.len()
        && f32.fields.iter().zip(&f64.fields).all(|(a, b)| {
            a.name == b.name
                && a.meaning == b.meaning
                && a.unit == b.unit
                && a.coordinate == b.coordinate
                && (a.ty == b.ty || (a.ty == "f32" && b.ty == "f64"))
        });
    same.then(|| {
        table(
            &[
                "offset F32",
                "offset F64",
                "size",
                "type",
                "field",
                "coordinate",
                "unit",
                "meaning",
            ],
            f32.fields.iter().zip(&f64.fields).map(|(a, b)| {
                let float = is_float(&a.ty);
                vec![
                    a.offset.to_string(),
                    b.offset.to_string(),
                    if float {
                        "S".to_owned()
                    } else {
                        a.size.to_string()
                    },
                    if float { "fS".to_owned() } else { a.ty.clone() },
                    code(&a.name),
                    code(a.coordinate.as_deref().unwrap_or("")),
                    unit(a),
                    a.meaning.clone(),
                ]
            }),
        )
    })
}

fn bits(head: &[&str], bits: &[Bit], width: u32) -> String {
    let top = bits.iter().map(|b| b.bit + 1).max().unwrap_or(0);
    table(
        head,
        bits.iter()
            .map(|b| vec![b.bit.to_string(), b.name.clone(), b.meaning.clone()])
            .chain(core::iter::once(vec![
                format!("{top}–{}", width - 1),
                "—".to_owned(),
                "0".to_owned(),
            ])),
    )
}

fn codes(head: &[&str], codes: &[Code], name: impl Fn(&str) -> String) -> String {
    table(
        head,
        codes
            .iter()
            .map(|c| vec![c.code.to_string(), name(&c.name), c.meaning.clone()]),
    )
}

/// Every rendered block: (marker name, table).
pub fn blocks(d: &Dictionary) -> Vec<(String, String)> {
    let mut out = vec![("message-types".to_owned(), message_types(d))];
    for m in &d.messages {
        let pair = |a: &str, b: &str| Some((d.message(a)?, d.message(b)?));
        let text = match m.name.as_str() {
            "HelloAck" | "SensorFrameF64" | "FlightFrameF64" | "ActuatorCommandF64" => continue,
            "SensorFrameF32" => {
                pair("SensorFrameF32", "SensorFrameF64").and_then(|(a, b)| payload_pair(a, b))
            }
            "FlightFrameF32" => {
                pair("FlightFrameF32", "FlightFrameF64").and_then(|(a, b)| payload_pair(a, b))
            }
            "ActuatorCommandF32" => pair("ActuatorCommandF32", "ActuatorCommandF64")
                .and_then(|(a, b)| payload_pair(a, b)),
            _ => Some(payload(m)),
        };
        let text =
            text.unwrap_or_else(|| format!("(the F32 and F64 variants of {} differ)\n", m.name));
        out.push((format!("payload:{}", m.name), text));
    }
    out.push((
        "commands".to_owned(),
        table(
            &["code", "command", "C header", "meaning"],
            d.commands.iter().map(|c| {
                vec![
                    c.code.to_string(),
                    title(&c.name),
                    format!("`DSR_COMMAND_{}`", c.name),
                    c.meaning.clone(),
                ]
            }),
        ),
    ));
    out.push((
        "stages".to_owned(),
        codes(&["value", "stage", "meaning"], &d.stages, title),
    ));
    out.push((
        "status-flags".to_owned(),
        bits(&["bit", "name", "set when"], &d.status_flags, 16),
    ));
    let top = d.faults.iter().map(|f| f.bit + 1).max().unwrap_or(0);
    let ft = table(
        &["bit", "name", "severity", "meaning"],
        d.faults
            .iter()
            .map(|f| {
                vec![
                    f.bit.to_string(),
                    f.name.clone(),
                    format!("{:?}", f.severity).to_lowercase(),
                    f.meaning.clone(),
                ]
            })
            .chain(core::iter::once(vec![
                format!("{top}–31"),
                "—".to_owned(),
                String::new(),
                "0".to_owned(),
            ])),
    );
    out.push(("faults".to_owned(), ft));
    out.push((
        "nack-reasons".to_owned(),
        codes(&["code", "name", "meaning"], &d.nack_reasons, str::to_owned),
    ));
    out.push((
        "events".to_owned(),
        table(
            &["id", "name", "severity", "arg", "meaning"],
            d.events.iter().map(|e| {
                vec![
                    format!("`0x{:04X}`", e.id),
                    e.name.clone(),
                    format!("{:?}", e.severity).to_lowercase(),
                    e.arg.clone(),
                    e.meaning.clone(),
                ]
            }),
        ),
    ));
    out.push((
        "node-keys".to_owned(),
        table(
            &["key", "name", "type", "unit", "range", "built-in"],
            d.node_keys.iter().map(|k| {
                vec![
                    format!("`0x{:04x}`", k.id),
                    format!("`{}`", k.name),
                    k.ty.clone(),
                    k.unit.clone(),
                    k.range.clone(),
                    k.default.to_string(),
                ]
            }),
        ),
    ));
    out
}

/// `doc` with every block replaced by its rendering, and the names of the blocks that
/// differed or were missing.
pub fn update(doc: &str, d: &Dictionary) -> (String, Vec<String>) {
    let mut text = doc.to_owned();
    let mut stale = Vec::new();
    for (name, table) in blocks(d) {
        let begin = format!("<!-- dictionary:{name}:begin -->\n");
        let end = format!("<!-- dictionary:{name}:end -->");
        let (Some(b), Some(e)) = (text.find(&begin), text.find(&end)) else {
            stale.push(format!("{name} (markers missing)"));
            continue;
        };
        let start = b + begin.len();
        if e < start {
            stale.push(format!("{name} (markers out of order)"));
            continue;
        }
        if text[start..e] != table {
            stale.push(name);
            text.replace_range(start..e, &table);
        }
    }
    (text, stale)
}

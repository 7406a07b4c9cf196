//! The C header's constants.

use super::*;

/// `#define NAME VALUE` of the header, VALUE evaluated (`3u`, `0x0100u`, `(1u << 4)`).
fn header_defines() -> BTreeMap<String, u64> {
    let text = include_str!("../../../controller-ffi/include/dsr_controller.h");
    let int = |s: &str| {
        let s = s.trim_end_matches('u');
        match s.strip_prefix("0x") {
            Some(h) => u64::from_str_radix(h, 16).ok(),
            None => s.parse().ok(),
        }
    };
    text.lines()
        .filter_map(|l| {
            let mut w = l.splitn(3, ' ');
            (w.next()? == "#define").then_some(())?;
            let (name, rest) = (w.next()?, w.next()?.trim());
            let value = match rest.find(')') {
                Some(end) if rest.starts_with('(') => &rest[..=end],
                _ => rest.split_whitespace().next()?,
            };
            let v = match value
                .strip_prefix("(1u << ")
                .and_then(|v| v.strip_suffix(')'))
            {
                Some(shift) => 1u64 << int(shift)?,
                None => int(value)?,
            };
            Some((name.to_owned(), v))
        })
        .collect()
}

fn prefixed(defs: &BTreeMap<String, u64>, prefix: &str) -> BTreeMap<String, u64> {
    defs.iter()
        .filter_map(|(n, v)| Some((n.strip_prefix(prefix)?.to_owned(), *v)))
        .collect()
}

/// `model.links[0].mass` -> `MODEL_LINKS_0_MASS`: the header's `DSR_KEY_*` names.
fn c_name(key: &str) -> String {
    let mut s: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').to_owned()
}

#[test]
fn header_constants_are_the_dictionarys() {
    let d = dict();
    let defs = header_defines();
    let expect = |items: Vec<(String, u64)>| items.into_iter().collect::<BTreeMap<_, _>>();
    assert_eq!(
        prefixed(&defs, "DSR_COMMAND_"),
        expect(
            d.commands
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    assert_eq!(
        prefixed(&defs, "DSR_MODE_"),
        expect(
            d.modes
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    assert_eq!(
        prefixed(&defs, "DSR_STAGE_"),
        expect(
            d.stages
                .iter()
                .map(|c| (c.name.clone(), u64::from(c.code)))
                .collect()
        )
    );
    let mut faults = expect(
        d.faults
            .iter()
            .map(|f| (f.name.clone(), 1u64 << f.bit))
            .collect(),
    );
    faults.insert("COUNT".to_owned(), d.faults.len() as u64);
    assert_eq!(prefixed(&defs, "DSR_FAULT_"), faults);
    let keys = prefixed(&defs, "DSR_KEY_");
    let ours = expect(
        d.config_keys
            .iter()
            .map(|k| (c_name(&k.name), u64::from(k.id)))
            .collect(),
    );
    assert_eq!(
        keys.len(),
        d.config_keys.len(),
        "one DSR_KEY_* per key, names unique"
    );
    assert_eq!(keys, ours, "DSR_KEY_*");
    // Events: one define per non-fault ID, the fault events from their base.
    let mut events = expect(
        d.events
            .iter()
            .filter(|e| !e.name.starts_with("FAULT_"))
            .map(|e| (e.name.clone(), u64::from(e.id)))
            .collect(),
    );
    events.insert(
        "FAULT_BASE".to_owned(),
        u64::from(controller::EventId::FAULT_BASE),
    );
    events.insert(
        "QUEUE_CAPACITY".to_owned(),
        controller::events::EVENT_CAPACITY as u64,
    );
    assert_eq!(prefixed(&defs, "DSR_EVENT_"), events, "DSR_EVENT_*");
    // Severities: the controller's codes and the dictionary's names, one define each.
    let severities: BTreeMap<String, u64> = (0..=u8::MAX)
        .filter_map(|c| controller::Severity::from_code(c).map(|s| (s, c)))
        .map(|(s, c)| (s.name().to_uppercase(), u64::from(c)))
        .collect();
    assert_eq!(
        prefixed(&defs, "DSR_SEVERITY_"),
        severities,
        "DSR_SEVERITY_*"
    );
    for e in &d.events {
        let name = format!("{:?}", e.severity).to_uppercase();
        assert!(
            severities.contains_key(&name),
            "{}: severity {name}",
            e.name
        );
    }
}

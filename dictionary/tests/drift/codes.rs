//! Faults, status flags, stages, Nack reasons and the mode-command codes.

use super::*;

const FAULTS: [(Faults, &str); 15] = [
    (Faults::INPUT_NON_FINITE, "INPUT_NON_FINITE"),
    (Faults::INPUT_OUT_OF_RANGE, "INPUT_OUT_OF_RANGE"),
    (Faults::TIME_NOT_MONOTONIC, "TIME_NOT_MONOTONIC"),
    (Faults::MODEL_SINGULAR, "MODEL_SINGULAR"),
    (Faults::FUNNEL_EDGE, "FUNNEL_EDGE"),
    (Faults::FUNNEL_WIDENED, "FUNNEL_WIDENED"),
    (Faults::DISTRIBUTION_SINGULAR, "DISTRIBUTION_SINGULAR"),
    (Faults::OUTPUT_NON_FINITE, "OUTPUT_NON_FINITE"),
    (Faults::SAFE_MODE, "SAFE_MODE"),
    (Faults::WATCHDOG, "WATCHDOG"),
    (Faults::FORCE_UNREACHABLE, "FORCE_UNREACHABLE"),
    (Faults::TIME_JUMP, "TIME_JUMP"),
    (Faults::ACTUATOR_MISMATCH, "ACTUATOR_MISMATCH"),
    (Faults::START_REFUSED, "START_REFUSED"),
    (Faults::OFF_PERIOD, "OFF_PERIOD"),
];

#[test]
fn faults_are_the_controllers() {
    use dsr_dictionary::Severity;
    let d = dict();
    assert_eq!(d.faults.len(), Faults::COUNT, "Faults::COUNT");
    assert_eq!(FAULTS.len(), Faults::COUNT, "this test's list");
    for (f, (bits, name)) in d.faults.iter().zip(FAULTS) {
        assert_eq!(bits.0.count_ones(), 1);
        assert_eq!((f.bit, f.name.as_str()), (bits.0.trailing_zeros(), name));
        assert_eq!(
            f.refusing,
            Faults::REFUSING.contains(bits),
            "{name} refusing"
        );
        // A refused step is an error; the safe mode (commanded or by the watchdog) critical.
        if f.refusing {
            assert_eq!(f.severity, Severity::Error, "{name}");
        }
        if bits == Faults::SAFE_MODE || bits == Faults::WATCHDOG {
            assert_eq!(f.severity, Severity::Critical, "{name}");
        }
    }
}

#[test]
fn status_flags_stages_and_reasons_are_the_protocols() {
    let d = dict();
    let flags = [
        (status_flags::ENABLED, "ENABLED"),
        (status_flags::SATURATED, "SATURATED"),
        (status_flags::SAFE_MODE, "SAFE_MODE"),
        (status_flags::WATCHDOG, "WATCHDOG"),
        (status_flags::CONFIG_PENDING, "CONFIG_PENDING"),
    ];
    let ours: Vec<_> = d
        .status_flags
        .iter()
        .map(|b| (b.bit, b.name.as_str()))
        .collect();
    let rust: Vec<_> = flags
        .iter()
        .map(|(b, n)| (b.trailing_zeros(), *n))
        .collect();
    assert_eq!(ours, rust, "status flags");

    let stages: Vec<_> = [Stage::Stabilize, Stage::Close, Stage::Dock]
        .iter()
        .map(|s| (*s as u32, format!("{s:?}").to_uppercase()))
        .collect();
    let ours: Vec<_> = d.stages.iter().map(|s| (s.code, s.name.clone())).collect();
    assert_eq!(ours, stages, "stages");

    let reasons: Vec<_> = (0..=u8::MAX)
        .filter_map(|c| NackReason::from_u8(c).map(|r| (u32::from(c), format!("{r:?}"))))
        .collect();
    let ours: Vec<_> = d
        .nack_reasons
        .iter()
        .map(|r| (r.code, r.name.clone()))
        .collect();
    assert_eq!(ours, reasons, "Nack reasons");
}

#[test]
fn one_code_per_mode_command_on_the_wire_and_in_the_c_abi() {
    let d = dict();
    let wire: Vec<_> = (0..=u8::MAX)
        .filter_map(|c| Mode::from_u8(c).map(|m| (u32::from(c), format!("{m:?}").to_uppercase())))
        .collect();
    let ours: Vec<_> = d
        .commands
        .iter()
        .map(|c| (c.code, c.name.clone()))
        .collect();
    assert_eq!(ours, wire, "ModeCommand codes");
    for m in Mode::ALL {
        assert_eq!(Mode::from_u8(m as u8), Some(m));
    }
    let c_abi = [
        (controller_ffi::DSR_COMMAND_ENABLE, "ENABLE"),
        (controller_ffi::DSR_COMMAND_DISABLE, "DISABLE"),
        (controller_ffi::DSR_COMMAND_RESET, "RESET"),
        (controller_ffi::DSR_COMMAND_SAFE, "SAFE"),
    ];
    let c_abi: Vec<_> = c_abi.iter().map(|(c, n)| (*c, (*n).to_owned())).collect();
    assert_eq!(ours, c_abi, "DSR_COMMAND_*");
    let modes = [
        (controller_ffi::DSR_MODE_STANDBY, "STANDBY"),
        (controller_ffi::DSR_MODE_ACTIVE, "ACTIVE"),
        (controller_ffi::DSR_MODE_SAFE, "SAFE"),
    ];
    let modes: Vec<_> = modes.iter().map(|(c, n)| (*c, (*n).to_owned())).collect();
    let ours: Vec<_> = d.modes.iter().map(|c| (c.code, c.name.clone())).collect();
    assert_eq!(ours, modes, "DSR_MODE_*");
}

#[test]
fn events_are_the_controllers() {
    use controller::events::{EventId, FAULT_EVENT_NAMES, FAULT_SEVERITY};
    use dsr_dictionary::Severity;
    let d = dict();
    let sev = |s: Severity| format!("{s:?}").to_lowercase();
    // Every ID the dictionary lists has the controller's name, and no other ID has one.
    let ours: Vec<_> = d.events.iter().map(|e| (e.id, e.name.as_str())).collect();
    let rust: Vec<_> = (0..=u16::MAX)
        .filter_map(|id| EventId(id).name().map(|n| (id, n)))
        .collect();
    assert_eq!(ours, rust, "event IDs and names");
    for e in &d.events {
        assert!(!e.arg.is_empty() && !e.meaning.is_empty(), "{}", e.name);
    }
    // A fault's event: its name and severity are the fault's; every fault has one.
    assert_eq!(FAULT_SEVERITY.len(), d.faults.len());
    for f in &d.faults {
        let id = EventId::fault(f.bit);
        let e = d.events.iter().find(|e| e.id == id.0).expect("fault event");
        assert_eq!(e.name, format!("FAULT_{}", f.name));
        assert_eq!(FAULT_EVENT_NAMES[f.bit as usize], e.name);
        assert_eq!(e.severity, f.severity, "{}", e.name);
        assert_eq!(
            FAULT_SEVERITY[f.bit as usize].name(),
            sev(f.severity),
            "{}",
            f.name
        );
    }
}

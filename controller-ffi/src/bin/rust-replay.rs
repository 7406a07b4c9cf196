//! `rust-replay`: the Rust controller (`controller::Controller`, no C ABI in between) over
//! the recorded mission inputs, writing the same per-step records as
//! `c/dsr_flight_loop --rate 0 --out` (layout in that file's header comment).
//!
//! It lives in this crate so that `cargo build -p controller-ffi` builds it with exactly
//! the dependency features of the static library: the controller's arithmetic depends on
//! them (nalgebra/simba use the `libm` crate without `std`, the platform's libm with it),
//! and a bit-for-bit comparison must compare one build with itself, not two math
//! libraries. `tests/c_programs.rs` compares the two files byte for byte.
//!
//!     rust-replay f64|f32 INPUT.bin OUTPUT.bin

use std::process::ExitCode;

use controller::{Config, Controller, Faults, Output, Real, Sensors, Telemetry};

/// (first step, steps) of mission.bin: firmware/tools/mission_table.py.
const WINDOWS: [(u32, u32); 4] = [(1450, 1500), (9900, 500), (14900, 500), (24500, 500)];

fn status_of<T: Real>(o: &Output<T>) -> i32 {
    let f = o.status.faults;
    if f.contains(Faults::INPUT_NON_FINITE) {
        1
    } else if f.contains(Faults::REFUSING) {
        2
    } else {
        0
    }
}

/// One record: status, then `dsr_output_*` and `dsr_telemetry_*` field by field, in the
/// header's order (written here from the controller's types, not through the C ABI).
fn record<T: Real>(
    o: &Output<T>,
    t: &Telemetry<T>,
    telemetry_size: u32,
    put: fn(&mut Vec<u8>, T),
    b: &mut Vec<u8>,
) {
    let u = |b: &mut Vec<u8>, v: u32| b.extend_from_slice(&v.to_le_bytes());
    let all = |b: &mut Vec<u8>, v: &[T]| v.iter().for_each(|x| put(b, *x));
    b.extend_from_slice(&status_of(o).to_le_bytes());
    let st = &o.status;
    all(b, &o.torques);
    put(b, st.funnel_margin);
    put(b, st.saturation);
    u(b, st.stage as u32);
    u(b, st.mode as u32);
    u(b, st.faults.0);
    u(b, st.latched.0);
    u(b, telemetry_size);
    u(b, 0);
    for v in [&t.x, &t.x_d, &t.x_plan, &t.xc, &t.e, &t.e_d] {
        all(b, v);
    }
    put(b, t.mu);
    all(b, &t.s);
    put(b, t.w_norm);
    all(b, &t.rho);
    put(b, t.fe);
    put(b, t.fd);
    all(b, &t.tau_x);
}

fn replay<T: Real>(
    table: &[u8],
    telemetry_size: u32,
    put: fn(&mut Vec<u8>, T),
) -> Result<Vec<u8>, String> {
    // The windows jump the clock forward while driving: the time-jump limit is lifted (as
    // the C programs do, key 0x0905).
    let mut cfg = Config::<T>::paper();
    cfg.input_limits.time_jump = controller::real::c(1e9);
    let mut c = Controller::<T>::new(cfg).map_err(|e| e.to_string())?;
    let steps = WINDOWS.iter().flat_map(|&(s, n)| s..s + n);
    let rows = table.chunks_exact(76);
    if rows.len() != 3000 {
        return Err(format!("{} rows, expected 3000", rows.len()));
    }
    let mut out = Vec::new();
    for (r, k) in rows.zip(steps) {
        let f = |i: usize| -> T {
            let v = f32::from_le_bytes([r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]]);
            controller::real::c(f64::from(v))
        };
        let s = Sensors {
            // Rounded from the f64 time, as mission.h does.
            t: controller::real::c(f64::from(k) * 1e-3),
            q: core::array::from_fn(f),
            qd: core::array::from_fn(|i| f(9 + i)),
            fe: f(18),
        };
        let o = c.step(&s);
        record(&o, c.telemetry(), telemetry_size, put, &mut out);
    }
    Ok(out)
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scalar, input, output] = args.as_slice() else {
        return Err("usage: rust-replay f64|f32 INPUT.bin OUTPUT.bin".into());
    };
    let table = std::fs::read(input).map_err(|e| format!("{input}: {e}"))?;
    let out = match scalar.as_str() {
        "f64" => replay::<f64>(&table, 328, |b, x| b.extend_from_slice(&x.to_le_bytes()))?,
        "f32" => replay::<f32>(&table, 168, |b, x| b.extend_from_slice(&x.to_le_bytes()))?,
        other => return Err(format!("scalar `{other}`: f64 or f32")),
    };
    std::fs::write(output, out).map_err(|e| format!("{output}: {e}"))
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rust-replay: {e}");
            ExitCode::from(2)
        }
    }
}

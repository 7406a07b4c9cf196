//! Output checksum of the Rust controller over the recorded mission inputs on the M4F:
//! the reference for the C program on the same core (controller-ffi/c/m4f/main.c, which
//! steps the same inputs through the C ABI). Prints `CHECKSUM <scalar> 0x...`; the
//! checksum (FNV-1a 64 over each step's status code, torque bits, faults, mode and stage,
//! little-endian) is defined in controller-ffi/c/mission.h. Compared by .ci/c-api.sh.
#![no_std]
#![no_main]

use controller::{Config, Controller, Faults, Output, Sensors};
use cortex_m_rt::entry;
use firmware::{exit, Scalar, SCALAR};

type S = Scalar;

/// Recorded inputs: per step 19 f32 (q[9], qd[9], fe), tools/mission_table.py.
static MISSION: &[u8] = include_bytes!("../../data/mission.bin");
/// (first step, steps), as in stepcost.rs and tools/mission_table.py.
const WINDOWS: [(u32, u32); 4] = [(1450, 1500), (9900, 500), (14900, 500), (24500, 500)];

struct Fnv(u64);
impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for x in b {
            self.0 ^= u64::from(*x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
}

fn status_code(o: &Output<S>) -> u32 {
    let f = o.status.faults;
    if f.contains(Faults::INPUT_NON_FINITE) {
        1
    } else if f.contains(Faults::REFUSING) {
        2
    } else {
        0
    }
}

#[entry]
fn main() -> ! {
    // The windows jump the clock forward while driving: the time-jump limit is lifted.
    let mut cfg = Config::<S>::paper();
    cfg.input_limits.time_jump = 1e9;
    let Ok(mut c) = Controller::<S>::new(cfg) else {
        defmt::println!("paper configuration refused");
        exit(1)
    };
    let mut sum = Fnv(0xcbf2_9ce4_8422_2325);
    let mut rows = MISSION.chunks_exact(19 * 4);
    let mut n = 0u32;
    for &(start, len) in WINDOWS.iter() {
        for i in 0..len {
            let Some(row) = rows.next() else {
                defmt::println!("mission.bin shorter than its windows");
                exit(1)
            };
            let mut v = [0.0 as S; 19];
            for (d, b) in v.iter_mut().zip(row.chunks_exact(4)) {
                *d = f32::from_le_bytes(<[u8; 4]>::try_from(b).unwrap_or([0; 4])) as S;
            }
            let mut s = Sensors {
                // Rounded from the f64 time, as mission.h does.
                t: (f64::from(start + i) * 1e-3) as S,
                q: [0.0; 9],
                qd: [0.0; 9],
                fe: v[18],
            };
            s.q.iter_mut().zip(v.iter()).for_each(|(d, x)| *d = *x);
            s.qd.iter_mut()
                .zip(v.iter().skip(9))
                .for_each(|(d, x)| *d = *x);
            let o = c.step(&s);
            sum.u32(status_code(&o));
            for t in o.torques {
                sum.bytes(&t.to_le_bytes());
            }
            sum.u32(o.status.faults.0);
            sum.u32(o.status.mode as u32);
            sum.u32(o.status.stage as u32);
            n += 1;
        }
    }
    defmt::println!("m4f Rust {=str}: steps {=u32}", SCALAR, n);
    defmt::println!("CHECKSUM {=str} {=u64:#x}", SCALAR, sum.0);
    exit(0)
}

//! The flight firmware: the controller node (`controller-node`, the same crate code the
//! host's std node runs) behind the HIL protocol on UART0.
//!
//! Data path: UART0 RX byte -> `Node::on_bytes` (COBS/CRC decoder, sensor frame ->
//! `Controller::step`, config upload, mode commands) -> answer frames -> UART0 TX. Between
//! bytes `Node::tick` runs the sensor watchdog and the heartbeats. The clock is SysTick
//! (extended to 64 bits in software; virtual time under QEMU -icount). Logging: defmt over semihosting.
#![no_std]
#![no_main]

use controller::Config;
use controller_node::{Node, NodeConfig};
use cortex_m_rt::entry;
use firmware::uart::Uart;
use firmware::{clock, exit, panic::LAST_K, Scalar, INSTRUCTIONS_PER_TICK, SCALAR};

/// Line rate programmed into BAUDDIV (QEMU moves bytes at once whatever the rate; on the
/// board it bounds the link, see hil-protocol's link budget).
const BAUD: u32 = 921_600;

/// Sensor watchdog (µs of the SysTick clock): Safe after this long without a new sensor
/// frame. Override at build time with `FIRMWARE_WATCHDOG_US` (e.g. a slow PIL host: under
/// `-icount shift=0` virtual time runs at QEMU's instruction rate, not wall-clock rate).
const WATCHDOG_US: u64 = match option_env!("FIRMWARE_WATCHDOG_US") {
    Some(s) => parse_u64(s),
    None => 5_000,
};

/// Logs the node's step cost every this many steps.
const COST_LOG_EVERY: u32 = 1000;

const fn parse_u64(s: &str) -> u64 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut v: u64 = 0;
    while i < b.len() {
        let d = b[i];
        assert!(
            d.is_ascii_digit(),
            "FIRMWARE_WATCHDOG_US must be decimal digits"
        );
        v = v * 10 + (d - b'0') as u64;
        i += 1;
    }
    v
}

/// Instructions spent in the `on_bytes` calls that stepped the controller (the step, the
/// decode of its last byte, the encode and transmission of the answer).
#[derive(Default)]
struct CostStats {
    n: u32,
    min: u32,
    max: u32,
    last: u32,
}

impl CostStats {
    fn record(&mut self, instructions: u32) {
        self.min = if self.n == 0 {
            instructions
        } else {
            self.min.min(instructions)
        };
        self.max = self.max.max(instructions);
        self.last = instructions;
        self.n = self.n.saturating_add(1);
    }
}

#[entry]
fn main() -> ! {
    firmware::panic_detection_canary();
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(2)
    };
    clock::start(cp.SYST);
    let mut clock_us = clock::Monotonic::new();
    let Some(mut uart) = Uart::take() else {
        exit(2)
    };
    uart.init(BAUD);

    let node_cfg = NodeConfig {
        watchdog_us: WATCHDOG_US,
        build_id: 0x4D34_0000 | u32::from(cfg!(feature = "f32")), // "M4" + scalar
        ..NodeConfig::default()
    };
    let mut node = match Node::<Scalar>::new(Config::paper(), node_cfg) {
        Ok(n) => n,
        Err(e) => {
            defmt::error!("paper configuration refused: {=str}", e.field);
            exit(3)
        }
    };
    defmt::info!(
        "firmware up: controller node ({=str}, {=u32} bytes of state) on UART0 at 0x40004000, watchdog {=u64} us",
        SCALAR,
        core::mem::size_of::<Node<Scalar>>() as u32,
        WATCHDOG_US
    );

    let mut cost = CostStats::default();
    loop {
        let now = clock_us.now_us();
        let Some(b) = uart.try_read() else {
            node.tick(now, &mut |bytes: &[u8]| uart.write_all(bytes));
            continue;
        };
        if uart.take_rx_overrun() {
            defmt::warn!("UART0 receive overrun: a byte was lost");
        }
        let before = node.last_k();
        let t0 = clock::ticks();
        node.on_bytes(now, &[b], &mut |bytes: &[u8]| uart.write_all(bytes));
        let t1 = clock::ticks();
        let after = node.last_k();
        if after.is_some() && after != before {
            // This byte completed a new sensor frame: one controller step ran.
            let k = after.unwrap_or(0);
            LAST_K.store(k, core::sync::atomic::Ordering::Release);
            cost.record(clock::elapsed(t0, t1).saturating_mul(INSTRUCTIONS_PER_TICK));
            // The next Telemetry frame carries this cost (of step k, frame handling
            // included): telemetry k + 1 reports step k.
            node.set_step_cost(cost.last);
            if cost.n % COST_LOG_EVERY == 0 {
                defmt::info!(
                    "node steps {=u32} (k {=u32}): step+link instructions last {=u32} min {=u32} max {=u32}",
                    cost.n,
                    k,
                    cost.last,
                    cost.min,
                    cost.max
                );
            }
        }
    }
}

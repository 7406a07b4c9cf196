//! CMSDK APB UART (ARM DDI0479C §4.3), as on the MPS2 boards and modelled by QEMU's
//! `cmsdk-apb-uart`: one-byte transmit and receive buffers, no FIFO, 8N1.
//!
//! | offset | register  | use here |
//! |--------|-----------|----------|
//! | 0x00   | DATA      | write: transmit a byte; read: the received byte (clears RXFULL) |
//! | 0x04   | STATE     | bit 0 TX full, bit 1 RX full, bit 2 TX overrun, bit 3 RX overrun (W1C) |
//! | 0x08   | CTRL      | bit 0 TX enable, bit 1 RX enable (interrupt enables left off) |
//! | 0x0C   | INTSTATUS | interrupt status / clear (unused: the driver polls) |
//! | 0x10   | BAUDDIV   | PCLK / baud, at least 16 (QEMU drops TX below 16) |

use core::sync::atomic::{AtomicBool, Ordering};

/// UART0 of the MPS2 AN385/AN386 images (QEMU `info mtree`: `uart` at 0x4000_4000).
pub const UART0_BASE: usize = 0x4000_4000;

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const STATE_RX_OVERRUN: u32 = 1 << 3;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;

/// APB clock of the MPS2 UARTs (25 MHz).
pub const PCLK_HZ: u32 = 25_000_000;

static UART0_TAKEN: AtomicBool = AtomicBool::new(false);

/// The UART0 driver; at most one exists (see [`Uart::take`]).
#[derive(Debug)]
pub struct Uart {
    base: usize,
}

impl Uart {
    /// The UART0 driver, once: `None` if it was taken already.
    pub fn take() -> Option<Self> {
        if UART0_TAKEN.swap(true, Ordering::AcqRel) {
            None
        } else {
            Some(Self { base: UART0_BASE })
        }
    }

    /// A second handle on UART0 for the panic handler.
    ///
    /// # Safety
    /// Nothing else may use UART0 afterwards (the panic handler never returns).
    pub unsafe fn steal() -> Self {
        Self { base: UART0_BASE }
    }

    fn read_reg(&self, offset: usize) -> u32 {
        // SAFETY: `base + offset` is one of the UART's 32-bit registers (mapped I/O on the
        // MPS2 boards, always accessible); volatile because the device changes it.
        unsafe { core::ptr::read_volatile((self.base + offset) as *const u32) }
    }

    fn write_reg(&mut self, offset: usize, value: u32) {
        // SAFETY: as in `read_reg`; `&mut self` makes this handle the only writer.
        unsafe { core::ptr::write_volatile((self.base + offset) as *mut u32, value) }
    }

    /// Sets the baud rate and enables the transmitter and the receiver (polled, no
    /// interrupts). In QEMU the rate only has to be valid: the bytes move at once.
    pub fn init(&mut self, baud: u32) {
        let div = (PCLK_HZ / baud.max(1)).max(16);
        self.write_reg(BAUDDIV, div);
        self.write_reg(CTRL, CTRL_TX_EN | CTRL_RX_EN);
    }

    /// Transmits `b` if the transmit buffer is free; `false` if it is busy.
    pub fn try_write(&mut self, b: u8) -> bool {
        if self.read_reg(STATE) & STATE_TX_FULL != 0 {
            return false;
        }
        self.write_reg(DATA, u32::from(b));
        true
    }

    /// Transmits `b`, waiting for the transmit buffer.
    pub fn write(&mut self, b: u8) {
        while !self.try_write(b) {
            core::hint::spin_loop();
        }
    }

    /// Transmits all of `bytes`, blocking.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write(b);
        }
    }

    /// The received byte, if one is waiting.
    pub fn try_read(&mut self) -> Option<u8> {
        if self.read_reg(STATE) & STATE_RX_FULL == 0 {
            return None;
        }
        // Reading DATA clears RX full; the byte is the low 8 bits.
        Some((self.read_reg(DATA) & 0xFF) as u8)
    }

    /// The next received byte, waiting for it.
    pub fn read(&mut self) -> u8 {
        loop {
            if let Some(b) = self.try_read() {
                return b;
            }
            core::hint::spin_loop();
        }
    }

    /// Whether a byte was lost to a receive overrun since the last call (and clears it).
    pub fn take_rx_overrun(&mut self) -> bool {
        let lost = self.read_reg(STATE) & STATE_RX_OVERRUN != 0;
        if lost {
            self.write_reg(STATE, STATE_RX_OVERRUN);
        }
        lost
    }
}

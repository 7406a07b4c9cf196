//! Hello / HelloAck: a session with a fresh controller; mode commands.

use hil_protocol::message::capability;
use hil_protocol::{
    Header, Hello, Message, Mode as WireMode, NackReason, Role, DICTIONARY_HASH, PROTOCOL_VERSION,
};

use controller::controller::{Command, Controller, Mode};
use controller::real::Real;

use crate::counters::inc;
use crate::{Node, Session};

impl<T: Real> Node<T> {
    pub(crate) fn on_hello<F: FnMut(&[u8])>(&mut self, h: &Header, hello: &Hello, out: &mut F) {
        if h.version != PROTOCOL_VERSION || !hello.is_compatible() {
            inc(&mut self.counters.version_mismatches);
            self.nack(h, NackReason::VersionMismatch, out);
            return;
        }
        if self.controller.mode() == Mode::Active {
            self.nack(h, NackReason::Busy, out);
            return;
        }
        if !hello.same_dictionary() {
            // Another dictionary: no session (frames are refused NotInThisMode). The
            // HelloAck names this node's hash, so the host's error can name both.
            inc(&mut self.counters.dictionary_mismatches);
            self.session = Session::Closed;
            self.send(&Message::HelloAck(self.hello_ack()), out);
            return;
        }
        // A new session: a fresh controller with the configuration in force, the node's
        // built-in settings (each session negotiates its own), nothing staged.
        if let Ok(fresh) = Controller::new(*self.controller.config()) {
            self.controller = fresh;
        }
        self.cfg = self.defaults;
        self.discard_staged();
        self.session = Session::Open;
        self.last_k = None;
        self.answer = None;
        self.last_frame_at = None;
        self.watchdog = false;
        self.watchdog_event = false;
        self.housekeeping_due = false;
        self.navigation_due = false;
        inc(&mut self.counters.hellos);
        self.send(&Message::HelloAck(self.hello_ack()), out);
    }

    /// This node's HelloAck: its version, capabilities, build and dictionary.
    fn hello_ack(&self) -> Hello {
        Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Controller,
            capabilities: capability::TELEMETRY
                | capability::CONFIG_BATCH
                | if self.cfg.f64_frames {
                    capability::F64_FRAMES
                } else {
                    0
                },
            build_id: self.cfg.build_id,
            dictionary: Some(DICTIONARY_HASH),
        }
    }

    pub(crate) fn on_mode(&mut self, m: WireMode) {
        inc(&mut self.counters.mode_commands);
        let cmd = match m {
            WireMode::Enable => Command::Enable,
            WireMode::Disable => Command::Disable,
            WireMode::Reset => Command::Reset,
            WireMode::Safe => Command::Safe,
        };
        self.controller.command(cmd);
        if cmd == Command::Reset {
            self.watchdog = false;
            self.watchdog_event = false;
            // Re-armed by the next sensor frame.
            self.last_frame_at = None;
        }
    }
}

//! The report printed after a run across the link: its counters and the node's.

use super::*;

impl<T: Transport> HostLink<T> {
    /// The report printed after a run.
    pub fn report_text(&self) -> String {
        let s = &self.stats;
        let c = self.decoder.counters();
        let mut r = format!(
            "link {} ({}, {:?} wire, telemetry every {}): {} steps, {} answered, {} lost in {} link-loss events (longest {}), {} paced deadline misses\n",
            self.name,
            if self.paced { "paced 1 ms" } else { "lockstep" },
            self.settings.wire,
            self.settings.telemetry_every,
            s.steps,
            s.answered,
            s.lost_steps,
            s.link_loss_events,
            s.longest_loss,
            s.deadline_misses
        );
        r += &format!(
            "  host tx: {} frames, {} bytes, {} retransmissions ({} after silence), {} config uploads\n",
            s.frames_sent, s.bytes_sent, s.retransmissions, s.timeouts, s.uploads
        );
        r += &format!(
            "  host rx: {} bytes, {} frames ok, {} rejected (crc {}, cobs {}, overlong {}, too short {}, length {}, type {}, bad length {}, field {}, version {}), seq gaps {}, seq duplicates {}, {} stale answers, {} telemetry ({} missing), {} heartbeats, {} nacks\n",
            s.bytes_received,
            c.frames_ok,
            c.rejected(),
            c.crc_errors,
            c.cobs_errors,
            c.overlong,
            c.too_short,
            c.length_mismatch,
            c.unknown_type,
            c.bad_length,
            c.invalid_field,
            c.version_mismatch,
            c.seq_gaps,
            c.seq_duplicates,
            s.stale_answers,
            s.telemetry_received,
            s.telemetry_missing,
            s.heartbeats_received,
            s.nacks
        );
        r += &format!(
            "  controller records: {} housekeeping, {} events received ({} not kept), {} navigation estimates ({} missing)\n",
            s.housekeeping_received,
            s.events_received,
            s.events_lost,
            s.navigation_received,
            s.navigation_missing
        );
        match &self.node_heartbeat {
            Some(h) => {
                r += &format!(
                    "  node rx (last heartbeat, node uptime {} ms): {} frames ok, {} rejected, seq gaps {}, seq duplicates {}\n",
                    h.uptime_ms, h.frames_ok, h.frames_rejected, h.seq_gaps, h.seq_duplicates
                )
            }
            None => r += "  node rx: no heartbeat received\n",
        }
        r += &format!(
            "  watchdog: {} answers flagged WATCHDOG{}\n",
            s.watchdog_answers,
            s.first_watchdog_step
                .map(|k| format!(", first at step {k}"))
                .unwrap_or_default()
        );
        if !self.step_costs.is_empty() {
            let mut c = self.step_costs.clone();
            c.sort_unstable();
            r += &format!(
                "  controller step cost (node-measured, from {} telemetry frames): min {}, median {}, max {}\n",
                c.len(),
                c[0],
                c[c.len() / 2],
                c[c.len() - 1]
            );
        }
        let f = self.injector.faults();
        if f.any() {
            r += &format!("  injected ({}):\n", f.describe());
            r += &format!(
                "    host -> controller: {}\n",
                self.injector.tx_stats().line()
            );
            r += &format!(
                "    controller -> host: {}\n",
                self.injector.rx_stats().line()
            );
        } else {
            r += "  injected: nothing\n";
        }
        let wall = if self.wall.is_zero() {
            self.opened.elapsed()
        } else {
            self.wall
        };
        let sim = s.steps as f64 * self.config.dt;
        r += &format!(
            "  wall {:.2} s for {:.2} s simulated ({:.1}x real time, link open to close)",
            wall.as_secs_f64(),
            sim,
            sim / wall.as_secs_f64().max(1e-9)
        );
        r
    }
}

impl<T: Transport> crate::link::Link for HostLink<T> {
    fn step_costs(&self) -> Vec<u32> {
        self.step_costs.clone()
    }

    fn report(&self) -> String {
        self.report_text()
    }

    fn finish_capture(&mut self) -> std::io::Result<()> {
        match &mut self.recorder {
            Some(r) => r.finish(),
            None => Ok(()),
        }
    }
}

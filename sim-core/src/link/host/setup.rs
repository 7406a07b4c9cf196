//! Setting the link up: handshake, configuration upload (the node's settings, then every
//! controller key, batched) and commit (PROTOCOL.md).

use super::*;
use crate::error::LinkError;
use hil_protocol::DICTIONARY_HASH;

impl<T: Transport> HostLink<T> {
    /// Handshake, configuration upload (the node's settings, then every controller key,
    /// batched) and commit: the node then runs with this host's watchdog, telemetry
    /// decimation, heartbeat period and step-jump bound, whatever its built-in defaults.
    pub fn setup(&mut self) -> Result<(), LinkError> {
        self.handshake()?;
        let batches = self.config_batches()?;
        self.upload(&batches)
    }

    /// Hello / HelloAck: the node speaks this protocol version and, for the `f64` wire,
    /// accepts `f64` frames.
    fn handshake(&mut self) -> Result<(), LinkError> {
        let hello = Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
            capabilities: capability::F64_FRAMES | capability::TELEMETRY | capability::CONFIG_BATCH,
            build_id: 0,
            dictionary: Some(DICTIONARY_HASH),
        });
        match self.request(&hello, "Hello")? {
            Message::HelloAck(h) if h.is_compatible() && !h.same_dictionary() => {
                return Err(LinkError::Dictionary {
                    link: self.name.clone(),
                    host: DICTIONARY_HASH,
                    node: h.dictionary,
                })
            }
            Message::HelloAck(h) if h.is_compatible() => {
                if self.settings.wire == Wire::F64 && h.capabilities & capability::F64_FRAMES == 0 {
                    return Err(LinkError::NoF64Frames {
                        link: self.name.clone(),
                    });
                }
            }
            Message::HelloAck(h) => {
                return Err(LinkError::Version {
                    link: self.name.clone(),
                    node: h.protocol_version,
                })
            }
            Message::Nack(n) => {
                return Err(LinkError::Nack {
                    link: self.name.clone(),
                    request: "Hello",
                    reason: n.reason,
                });
            }
            _ => return Err(self.unexpected("Hello")),
        }
        Ok(())
    }

    /// The configuration to upload, in batches of at most `CONFIG_BATCH_MAX` entries: the
    /// node's own settings first (a node that does not know them refuses this batch before
    /// anything of the controller's is staged), then every controller key.
    fn config_batches(&self) -> Result<Vec<Vec<ConfigEntry>>, LinkError> {
        let cfg = self.config.validated()?;
        let node = self.settings.node_config();
        let mut batches: Vec<Vec<ConfigEntry>> = vec![node_keys::KEYS
            .iter()
            .map(|&key| ConfigEntry {
                key,
                value: node_keys::get(&node, key).unwrap_or(f64::NAN),
            })
            .collect()];
        for chunk in config_keys::KEYS.chunks(CONFIG_BATCH_MAX) {
            let mut entries = Vec::with_capacity(chunk.len());
            for &key in chunk {
                let value = config_keys::get(&cfg, key)
                    .ok_or(LinkError::Invariant("a key of the table has no value"))?;
                entries.push(ConfigEntry { key, value });
            }
            batches.push(entries);
        }
        Ok(batches)
    }

    /// Stages every batch and commits, up to `uploads` times (a commit refused as
    /// inconsistent means entries were lost or staged twice on the way).
    fn upload(&mut self, batches: &[Vec<ConfigEntry>]) -> Result<(), LinkError> {
        for upload in 1..=self.settings.uploads {
            inc(&mut self.stats.uploads);
            // Distinct keys acknowledged (each is in one batch).
            let mut count: u16 = 0;
            for entries in batches {
                let mut batch = ConfigSetBatch::default();
                for e in entries {
                    batch
                        .entries
                        .push(*e)
                        .map_err(|_| LinkError::Invariant("batch overflow"))?;
                }
                match self.request(&Message::ConfigSetBatch(batch), "ConfigSetBatch")? {
                    Message::ConfigAck(_) => count += entries.len() as u16,
                    Message::Nack(n) => {
                        let first = entries[0].key;
                        return Err(match node_keys::name(first) {
                            Some(_) => LinkError::NodeSettingsRefused {
                                link: self.name.clone(),
                                reason: n.reason,
                                asked: entries
                                    .iter()
                                    .map(|e| (node_keys::name(e.key).unwrap_or("?"), e.value))
                                    .collect(),
                            },
                            None => LinkError::BatchRefused {
                                link: self.name.clone(),
                                first_key: first,
                                reason: n.reason,
                            },
                        });
                    }
                    _ => return Err(self.unexpected("ConfigSetBatch")),
                }
            }
            match self.request(
                &Message::ConfigCommit(ConfigCommit { count }),
                "ConfigCommit",
            )? {
                Message::ConfigAck(_) => {
                    self.setup_msgs.clear();
                    return Ok(());
                }
                // Valid here, so Inconsistent means entries were lost or staged twice.
                Message::Nack(n)
                    if n.reason == NackReason::Inconsistent && upload < self.settings.uploads =>
                {
                    continue
                }
                Message::Nack(n) => {
                    return Err(LinkError::Nack {
                        link: self.name.clone(),
                        request: "ConfigCommit",
                        reason: n.reason,
                    })
                }
                _ => return Err(self.unexpected("ConfigCommit")),
            }
        }
        Err(LinkError::UploadFailed {
            link: self.name.clone(),
            uploads: self.settings.uploads,
        })
    }

    /// Tunes the node's navigation: the `nav.*` keys that differ from what was uploaded,
    /// staged and committed (nothing is sent when none differs).
    pub(super) fn configure_nav(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        let mut cfg = self.config;
        cfg.nav = *nav;
        let cfg = cfg.validated()?;
        let mut changed = Vec::new();
        for &key in config_keys::KEYS.iter() {
            let value = config_keys::get(&cfg, key)
                .ok_or(LinkError::Invariant("a key of the table has no value"))?;
            let before = config_keys::get(&self.config, key);
            if before.map(f64::to_bits) != Some(value.to_bits()) {
                changed.push(ConfigEntry { key, value });
            }
        }
        if changed.is_empty() {
            return Ok(());
        }
        let batches: Vec<Vec<ConfigEntry>> = changed
            .chunks(CONFIG_BATCH_MAX)
            .map(<[ConfigEntry]>::to_vec)
            .collect();
        self.upload(&batches)?;
        self.config = cfg;
        Ok(())
    }

    fn unexpected(&self, request: &'static str) -> LinkError {
        LinkError::Unexpected {
            link: self.name.clone(),
            request,
        }
    }
}

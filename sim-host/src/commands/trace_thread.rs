//! `trace.csv` written on a thread of its own, so that formatting the rows (as costly as
//! flying them) runs on a second core while the flight goes on.
//!
//! The flight hands rows in batches through a bounded channel: at most [`IN_FLIGHT`]
//! batches of [`BATCH`] rows wait, so a slow disk slows the flight instead of filling
//! memory. The writer stops at its first error; the flight sees it at its next batch
//! (the writer thread has ended, its error is joined and returned) and stops there.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

use sim_core::trace::{TraceRow, TraceWriter};

/// Rows per batch handed to the writer.
const BATCH: usize = 500;
/// Batches waiting for the writer at most.
const IN_FLIGHT: usize = 4;

/// The channel to the writer thread and the thread (its result is the first error).
type Writer = (SyncSender<Vec<TraceRow>>, JoinHandle<io::Result<()>>);

/// The writer thread of one `trace.csv`.
#[derive(Debug)]
pub struct TraceThread {
    batch: Vec<TraceRow>,
    /// `None` once the writer is joined.
    writer: Option<Writer>,
}

impl TraceThread {
    /// Creates `path`, writes the header (here, so that a file that cannot be created is
    /// an error before the flight) and starts the writer.
    pub fn create(path: &Path, navigation: bool) -> io::Result<Self> {
        let file = File::create(path)?;
        let mut trace = TraceWriter::with_columns(BufWriter::new(file), navigation)?;
        let (tx, rx) = sync_channel::<Vec<TraceRow>>(IN_FLIGHT);
        let handle = std::thread::Builder::new()
            .name("trace.csv".into())
            .spawn(move || {
                for batch in rx {
                    for row in &batch {
                        trace.row(row)?;
                    }
                }
                let file = trace.finish()?.into_inner().map_err(|e| e.into_error())?;
                file.sync_all()
            })?;
        Ok(Self {
            batch: Vec::with_capacity(BATCH),
            writer: Some((tx, handle)),
        })
    }

    /// Appends one row; the writer's error if it has stopped.
    pub fn row(&mut self, row: &TraceRow) -> io::Result<()> {
        self.batch.push(*row);
        if self.batch.len() < BATCH {
            return Ok(());
        }
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        self.send(full)
    }

    /// Writes the last rows, flushes and syncs the file: the first error of the writer.
    pub fn finish(mut self) -> io::Result<()> {
        let last = std::mem::take(&mut self.batch);
        self.send(last)?;
        self.join()
    }

    /// Hands a batch to the writer; if it has stopped, joins it for its error.
    fn send(&mut self, batch: Vec<TraceRow>) -> io::Result<()> {
        match &self.writer {
            Some((tx, _)) if tx.send(batch).is_ok() => Ok(()),
            // The receiver is gone: the writer returned, with its error.
            Some(_) => match self.join() {
                Ok(()) => Err(io::Error::other("trace writer ended early")),
                Err(e) => Err(e),
            },
            None => Err(io::Error::other("trace writer already stopped")),
        }
    }

    /// Closes the channel and waits for the writer's result.
    fn join(&mut self) -> io::Result<()> {
        let Some((tx, handle)) = self.writer.take() else {
            return Err(io::Error::other("trace writer already stopped"));
        };
        drop(tx);
        handle
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("trace writer panicked")))
    }
}

impl Drop for TraceThread {
    /// A flight that ends without [`TraceThread::finish`] (an error elsewhere) still waits
    /// for its writer, so no thread outlives the file it writes.
    fn drop(&mut self) {
        let _ = self.join();
    }
}

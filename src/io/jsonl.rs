//! JSON Lines dump of the event model: the first line holds the run
//! information (`{"run": ...}`), then one line per event (`{"event": ...}`),
//! each as serde serialises [`RunInfo`] and [`Event`]. For inspection and for
//! Python users (`json.loads` per line). Non-finite numbers become `null`.

use crate::error::{Error, Result};
use crate::event::{Event, RunInfo};
use crate::io::EventBuffer;
use std::io::Write;

/// JSON Lines writer.
pub struct Writer<W: Write> {
    inner: W,
    wrote_run: bool,
    buf: EventBuffer,
}

#[derive(serde::Serialize)]
struct RunLine<'a> {
    run: &'a RunInfo,
}

#[derive(serde::Serialize)]
struct EventLine<'a> {
    event: &'a Event,
}

impl<W: Write> Writer<W> {
    /// A writer on `inner`.
    pub fn new(inner: W) -> Self {
        Writer {
            inner,
            wrote_run: false,
            buf: EventBuffer::default(),
        }
    }

    fn write_run(&mut self, run: &RunInfo) -> Result<()> {
        if !self.wrote_run {
            self.wrote_run = true;
            self.buf.clear();
            serde_json::to_writer(&mut *self.buf, &RunLine { run })
                .map_err(|e| Error::Usage(e.to_string()))?;
            self.buf.push(b'\n');
            self.inner
                .write_all(&self.buf)
                .map_err(|e| Error::io("output", e))?;
        }
        Ok(())
    }

    /// The underlying output, mutably.
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.inner
    }

    /// Write the run line now if it has not been written.
    pub fn write_header(&mut self, run: &RunInfo) -> Result<()> {
        self.write_run(run)
    }

    /// Keep formatted events in this writer's buffer instead of writing them
    /// to the output (see [`crate::io::AnyWriter::keep_events`]); [`Self::kept`] gives
    /// them. The run line must have been skipped.
    pub fn keep_events(&mut self) {
        debug_assert!(self.wrote_run);
        self.buf.keep();
    }

    /// The events kept so far, when the writer keeps them (see [`Self::keep_events`]).
    pub fn kept(&mut self) -> Option<&mut Vec<u8>> {
        self.buf.kept()
    }

    /// Treat the run line as written.
    pub fn skip_header(&mut self) {
        self.wrote_run = true;
    }

    /// Write one event (the run line first, once).
    pub fn write_event(&mut self, event: &Event, run: &RunInfo) -> Result<()> {
        self.write_run(run)?;
        self.buf.start_event();
        serde_json::to_writer(&mut *self.buf, &EventLine { event })
            .map_err(|e| Error::Usage(e.to_string()))?;
        self.buf.push(b'\n');
        self.buf
            .end_event(&mut self.inner)
            .map_err(|e| Error::io("output", e))
    }

    /// Finish (writes the run line if no event was written) and return the output.
    pub fn finish(mut self, run: &RunInfo) -> Result<W> {
        self.write_run(run)?;
        self.inner.flush().map_err(|e| Error::io("output", e))?;
        Ok(self.inner)
    }
}

//! JSON Lines dump of the event model: the first line holds the run
//! information (`{"run": ...}`), then one line per event (`{"event": ...}`),
//! each as serde serialises [`RunInfo`] and [`Event`]. For inspection and for
//! Python users (`json.loads` per line). JSON has no NaN or infinity: NaN
//! becomes `null`, +inf and -inf `1e999` and `-1e999`, numbers beyond the
//! largest double that JSON readers turn back into infinities (Python's
//! `json`, JavaScript's `JSON.parse`; serde_json refuses them as out of
//! range), so inf is not lost as NaN.

use crate::error::{Error, Result};
use crate::event::{Event, RunInfo};
use crate::io::EventBuffer;
use serde::ser::{self, Serialize, Serializer};
use std::io::Write;

/// `value` as JSON into `out`, infinities as `1e999` and `-1e999` (serde_json
/// writes them as `null`, as NaN: [`Ser`] and [`Infinities`]).
fn to_json<T: Serialize>(out: &mut Vec<u8>, value: &T) -> Result<()> {
    let mut json = serde_json::Serializer::with_formatter(out, Infinities);
    value
        .serialize(Ser(&mut json))
        .map_err(|e| Error::Usage(e.to_string()))
}

/// The stand-ins that carry an infinity through serde_json to [`Infinities`]:
/// serde_json hands non-finite floats to its formatter as `null`, the same
/// as NaN, but u128 values as they are, and the event model has none.
const PLUS_INF: u128 = u128::MAX;
const MINUS_INF: u128 = u128::MAX - 1;

/// serde_json's compact formatting, with the stand-ins written as the
/// numbers that read back as infinities.
struct Infinities;

impl serde_json::ser::Formatter for Infinities {
    fn write_u128<W: ?Sized + Write>(
        &mut self,
        writer: &mut W,
        value: u128,
    ) -> std::io::Result<()> {
        match value {
            PLUS_INF => writer.write_all(b"1e999"),
            MINUS_INF => writer.write_all(b"-1e999"),
            _ => writer.write_all(itoa::Buffer::new().format(value).as_bytes()),
        }
    }
}

/// A serializer that hands infinite floats on as the u128 stand-ins, and
/// everything else as it is (also in every sequence, map and struct below:
/// their values are wrapped in [`Val`]).
struct Ser<S>(S);

/// A value serialised through [`Ser`].
struct Val<'a, T: ?Sized>(&'a T);

impl<T: ?Sized + Serialize> Serialize for Val<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(Ser(s))
    }
}

impl<S: Serializer> Ser<S> {
    fn float(self, v: f64) -> std::result::Result<S::Ok, S::Error> {
        if v == f64::INFINITY {
            self.0.serialize_u128(PLUS_INF)
        } else if v == f64::NEG_INFINITY {
            self.0.serialize_u128(MINUS_INF)
        } else {
            self.0.serialize_f64(v)
        }
    }
}

/// Forward `$name(self, v: $t)` to the inner serializer.
macro_rules! forward {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, v: $t) -> std::result::Result<S::Ok, S::Error> {
            self.0.$name(v)
        })*
    };
}

impl<S: Serializer> Serializer for Ser<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Ser<S::SerializeSeq>;
    type SerializeTuple = Ser<S::SerializeTuple>;
    type SerializeTupleStruct = Ser<S::SerializeTupleStruct>;
    type SerializeTupleVariant = Ser<S::SerializeTupleVariant>;
    type SerializeMap = Ser<S::SerializeMap>;
    type SerializeStruct = Ser<S::SerializeStruct>;
    type SerializeStructVariant = Ser<S::SerializeStructVariant>;

    forward!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_char: char, serialize_str: &str,
        serialize_bytes: &[u8], serialize_unit_struct: &'static str);

    fn serialize_u128(self, v: u128) -> std::result::Result<S::Ok, S::Error> {
        if v >= MINUS_INF {
            return Err(ser::Error::custom("u128 values this large are not written"));
        }
        self.0.serialize_u128(v)
    }
    fn serialize_f32(self, v: f32) -> std::result::Result<S::Ok, S::Error> {
        if v.is_infinite() {
            return self.float(f64::from(v));
        }
        self.0.serialize_f32(v)
    }
    fn serialize_f64(self, v: f64) -> std::result::Result<S::Ok, S::Error> {
        self.float(v)
    }
    fn serialize_none(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_some(&Val(v))
    }
    fn serialize_unit(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_unit_variant(name, index, variant)
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        v: &T,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_newtype_struct(name, &Val(v))
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        v: &T,
    ) -> std::result::Result<S::Ok, S::Error> {
        self.0
            .serialize_newtype_variant(name, index, variant, &Val(v))
    }
    fn serialize_seq(
        self,
        len: Option<usize>,
    ) -> std::result::Result<Self::SerializeSeq, S::Error> {
        self.0.serialize_seq(len).map(Ser)
    }
    fn serialize_tuple(self, len: usize) -> std::result::Result<Self::SerializeTuple, S::Error> {
        self.0.serialize_tuple(len).map(Ser)
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeTupleStruct, S::Error> {
        self.0.serialize_tuple_struct(name, len).map(Ser)
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeTupleVariant, S::Error> {
        self.0
            .serialize_tuple_variant(name, index, variant, len)
            .map(Ser)
    }
    fn serialize_map(
        self,
        len: Option<usize>,
    ) -> std::result::Result<Self::SerializeMap, S::Error> {
        self.0.serialize_map(len).map(Ser)
    }
    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeStruct, S::Error> {
        self.0.serialize_struct(name, len).map(Ser)
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> std::result::Result<Self::SerializeStructVariant, S::Error> {
        self.0
            .serialize_struct_variant(name, index, variant, len)
            .map(Ser)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// The compound serializers: `$method(value)` for each, values through [`Val`].
macro_rules! compound {
    ($($trait:ident: $method:ident),*) => {
        $(impl<S: ser::$trait> ser::$trait for Ser<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn $method<T: ?Sized + Serialize>(&mut self, v: &T) -> std::result::Result<(), S::Error> {
                self.0.$method(&Val(v))
            }
            fn end(self) -> std::result::Result<S::Ok, S::Error> {
                self.0.end()
            }
        })*
    };
}

compound!(SerializeSeq: serialize_element, SerializeTuple: serialize_element,
    SerializeTupleStruct: serialize_field, SerializeTupleVariant: serialize_field);

impl<S: ser::SerializeMap> ser::SerializeMap for Ser<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> std::result::Result<(), S::Error> {
        self.0.serialize_key(&Val(k))
    }
    fn serialize_value<T: ?Sized + Serialize>(
        &mut self,
        v: &T,
    ) -> std::result::Result<(), S::Error> {
        self.0.serialize_value(&Val(v))
    }
    fn end(self) -> std::result::Result<S::Ok, S::Error> {
        self.0.end()
    }
}

/// The struct serializers: fields through [`Val`], skipped fields passed on.
macro_rules! structs {
    ($($trait:ident),*) => {
        $(impl<S: ser::$trait> ser::$trait for Ser<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn serialize_field<T: ?Sized + Serialize>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> std::result::Result<(), S::Error> {
                self.0.serialize_field(key, &Val(v))
            }
            fn skip_field(&mut self, key: &'static str) -> std::result::Result<(), S::Error> {
                self.0.skip_field(key)
            }
            fn end(self) -> std::result::Result<S::Ok, S::Error> {
                self.0.end()
            }
        })*
    };
}

structs!(SerializeStruct, SerializeStructVariant);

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
            to_json(&mut self.buf, &RunLine { run })?;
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
        to_json(&mut self.buf, &EventLine { event })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::FourVector;
    use crate::Particle;

    /// +inf and -inf are written as numbers that read back as infinities
    /// (they were `null`, as NaN, and the two could not be told apart);
    /// NaN stays `null`, finite numbers are written as serde_json writes them.
    #[test]
    fn infinities_are_written_as_numbers_that_read_back_as_infinities() {
        let mut event = Event::new();
        let p = FourVector::new(f64::NAN, f64::NEG_INFINITY, f64::INFINITY, 1.5);
        event.add_particle(Particle::new(22, 1, p, 0.0));
        event.weights = vec![f64::INFINITY, 0.25, f64::NAN];
        let mut w = Writer::new(Vec::new());
        w.write_event(&event, &RunInfo::default()).unwrap();
        let text = String::from_utf8(w.finish(&RunInfo::default()).unwrap()).unwrap();
        let line = text.lines().nth(1).unwrap();
        assert!(
            line.contains(r#"{"px":null,"py":-1e999,"pz":1e999,"e":1.5}"#),
            "{line}"
        );
        assert!(line.contains("[1e999,0.25,null]"), "{line}");
        // (as a reader parses a JSON number into a double)
        assert_eq!("1e999".parse::<f64>(), Ok(f64::INFINITY));
        assert_eq!("-1e999".parse::<f64>(), Ok(f64::NEG_INFINITY));
        let mut finite = Event::new();
        let p = FourVector::new(1e-300, -2.5, 3e300, 0.1);
        finite.add_particle(Particle::new(22, 1, p, f64::MIN_POSITIVE));
        finite.weights = vec![f64::MAX, -0.0];
        let mut w = Writer::new(Vec::new());
        w.write_event(&finite, &RunInfo::default()).unwrap();
        let text = String::from_utf8(w.finish(&RunInfo::default()).unwrap()).unwrap();
        let line = text.lines().nth(1).unwrap();
        let plain = serde_json::to_string(&EventLine { event: &finite }).unwrap();
        assert_eq!(line, plain);
    }
}

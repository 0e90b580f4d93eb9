//! `pbd.log`: MCAP logs (as written by `pbd-ctrl`) into numpy arrays.
//!
//! Channels are expected in the encoding `pbd-ctrl` writes, which Foxglove also plots: message
//! encoding `cdr` (little-endian) with `ros2msg` schemas made of numeric scalars, fixed-size
//! numeric arrays (`float64[32] q`) and strings; chunks may be uncompressed or zstd-compressed. Every field becomes one array with one row per
//! message (`(K,)` or `(K, N)`), plus `log_time` in seconds. The standard ROS 2 channels of the
//! `ros2` profile (`/tf`, `/joint_states`, ...) are skipped.

use crate::convert::value_error;
use numpy::ndarray::{Array1, Array2};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    Bool,
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
    Str,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Self::Bool,
            "uint8" | "byte" | "char" => Self::U8,
            "int8" => Self::I8,
            "uint16" => Self::U16,
            "int16" => Self::I16,
            "uint32" => Self::U32,
            "int32" => Self::I32,
            "uint64" => Self::U64,
            "int64" => Self::I64,
            "float32" => Self::F32,
            "float64" => Self::F64,
            "string" => Self::Str,
            _ => return None,
        })
    }
    /// Size and CDR alignment in bytes (strings align their u32 length).
    fn size(self) -> usize {
        match self {
            Self::Bool | Self::U8 | Self::I8 => 1,
            Self::U16 | Self::I16 => 2,
            Self::U32 | Self::I32 | Self::F32 | Self::Str => 4,
            Self::U64 | Self::I64 | Self::F64 => 8,
        }
    }
}

#[derive(Debug)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

/// The subset of the ros2msg grammar that logs use: `type name` and `type[N] name`,
/// comments and constants skipped.
fn parse_schema(text: &str) -> Result<Vec<Field>, String> {
    let mut fields = Vec::new();
    for (line_no, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() || line.contains('=') {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (ty, name) = match (parts.next(), parts.next()) {
            (Some(t), Some(n)) => (t, n),
            _ => {
                return Err(format!(
                    "schema line {}: expected `type name`, got `{raw}`",
                    line_no + 1
                ))
            }
        };
        let (base, count) = match ty.split_once('[') {
            None => (ty, 1),
            Some((base, rest)) => {
                let n = rest.strip_suffix(']').and_then(|n| n.parse::<usize>().ok());
                match n {
                    Some(n) if n > 0 => (base, n),
                    _ => {
                        return Err(format!(
                            "schema line {}: only fixed-size arrays are supported, got `{ty}`",
                            line_no + 1
                        ))
                    }
                }
            }
        };
        let scalar = Scalar::parse(base)
            .ok_or_else(|| format!("schema line {}: unsupported type `{base}`", line_no + 1))?;
        if scalar == Scalar::Str && count != 1 {
            return Err(format!(
                "schema line {}: string arrays are not supported",
                line_no + 1
            ));
        }
        fields.push(Field {
            name: name.to_string(),
            scalar,
            count,
        });
    }
    Ok(fields)
}

/// Decoded values of one field across messages.
enum Column {
    Float(Vec<f64>),
    Signed(Vec<i64>),
    Unsigned(Vec<u64>),
    Bool(Vec<bool>),
    Text(Vec<String>),
}

impl Column {
    fn new(s: Scalar) -> Self {
        match s {
            Scalar::F32 | Scalar::F64 => Self::Float(Vec::new()),
            Scalar::I8 | Scalar::I16 | Scalar::I32 | Scalar::I64 => Self::Signed(Vec::new()),
            Scalar::U8 | Scalar::U16 | Scalar::U32 | Scalar::U64 => Self::Unsigned(Vec::new()),
            Scalar::Bool => Self::Bool(Vec::new()),
            Scalar::Str => Self::Text(Vec::new()),
        }
    }
}

struct Channel {
    fields: Vec<Field>,
    columns: Vec<Column>,
    log_time: Vec<f64>,
}

struct Cursor<'a> {
    body: &'a [u8],
    pos: usize,
}

impl Cursor<'_> {
    fn take(&mut self, size: usize, align: usize) -> Result<&[u8], String> {
        self.pos = self.pos.div_ceil(align) * align;
        let end = self.pos + size;
        let bytes = self
            .body
            .get(self.pos..end)
            .ok_or_else(|| format!("message ends at byte {} but needs {end}", self.body.len()))?;
        self.pos = end;
        Ok(bytes)
    }
}

fn read_n<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(&b[..N]);
    a
}

impl Channel {
    fn decode(&mut self, data: &[u8], log_time: u64) -> Result<(), String> {
        match data.get(..2) {
            Some([0x00, 0x01]) => {}
            Some(h) => {
                return Err(format!(
                    "unsupported CDR encapsulation {h:?} (need little-endian CDR)"
                ))
            }
            None => return Err("empty message".into()),
        }
        let mut c = Cursor {
            body: &data[4.min(data.len())..],
            pos: 0,
        };
        for (f, col) in self.fields.iter().zip(&mut self.columns) {
            for _ in 0..f.count {
                let b = c.take(f.scalar.size(), f.scalar.size())?;
                match (f.scalar, &mut *col) {
                    (Scalar::F64, Column::Float(v)) => v.push(f64::from_le_bytes(read_n(b))),
                    (Scalar::F32, Column::Float(v)) => v.push(f32::from_le_bytes(read_n(b)) as f64),
                    (Scalar::U64, Column::Unsigned(v)) => v.push(u64::from_le_bytes(read_n(b))),
                    (Scalar::U32, Column::Unsigned(v)) => {
                        v.push(u32::from_le_bytes(read_n(b)) as u64)
                    }
                    (Scalar::U16, Column::Unsigned(v)) => {
                        v.push(u16::from_le_bytes(read_n(b)) as u64)
                    }
                    (Scalar::U8, Column::Unsigned(v)) => v.push(b[0] as u64),
                    (Scalar::I64, Column::Signed(v)) => v.push(i64::from_le_bytes(read_n(b))),
                    (Scalar::I32, Column::Signed(v)) => {
                        v.push(i32::from_le_bytes(read_n(b)) as i64)
                    }
                    (Scalar::I16, Column::Signed(v)) => {
                        v.push(i16::from_le_bytes(read_n(b)) as i64)
                    }
                    (Scalar::I8, Column::Signed(v)) => v.push(b[0] as i8 as i64),
                    (Scalar::Bool, Column::Bool(v)) => v.push(b[0] != 0),
                    (Scalar::Str, Column::Text(v)) => {
                        let len = u32::from_le_bytes(read_n(b)) as usize;
                        let s = c.take(len, 1)?;
                        let s = s.strip_suffix(&[0]).unwrap_or(s);
                        v.push(String::from_utf8_lossy(s).into_owned());
                    }
                    _ => unreachable!("columns are created from their fields"),
                }
            }
        }
        self.log_time.push(log_time as f64 * 1e-9);
        Ok(())
    }

    fn into_dict<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let k = self.log_time.len();
        d.set_item("log_time", Array1::from(self.log_time).into_pyarray(py))?;
        for (f, col) in self.fields.iter().zip(self.columns) {
            let n = f.count;
            macro_rules! put {
                ($v:expr) => {
                    if n == 1 {
                        d.set_item(&f.name, Array1::from($v).into_pyarray(py))?
                    } else {
                        let a = Array2::from_shape_vec((k, n), $v).map_err(value_error)?;
                        d.set_item(&f.name, a.into_pyarray(py))?
                    }
                };
            }
            match col {
                Column::Float(v) => put!(v),
                Column::Signed(v) => put!(v),
                Column::Unsigned(v) => put!(v),
                Column::Bool(v) => put!(v),
                Column::Text(v) => d.set_item(&f.name, PyList::new(py, v)?)?,
            }
        }
        Ok(d)
    }
}

/// Reads every channel of an MCAP file: `{topic: {field: array, "log_time": seconds}}`
/// (the standard ROS 2 channels `/tf`, `/joint_states`, the wrenches, `/parts` and
/// `/robot_description` are skipped: open those with ROS 2 tools or Foxglove). With
/// `allow_truncated`, a file cut short (a crashed writer) yields the messages before the cut
/// instead of an error.
#[pyfunction]
#[pyo3(signature = (path, allow_truncated=false))]
fn read_mcap<'py>(
    py: Python<'py>,
    path: &str,
    allow_truncated: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let bytes = std::fs::read(path).map_err(|e| value_error(format!("{path}: {e}")))?;
    let mut options = enumset::EnumSet::new();
    if allow_truncated {
        options.insert(mcap::read::Options::IgnoreEndMagic);
    }
    let stream = mcap::MessageStream::new_with_options(&bytes, options)
        .map_err(|e| value_error(format!("{path}: {e}")))?;
    let mut channels: BTreeMap<String, Channel> = BTreeMap::new();
    for message in stream {
        let message = match message {
            Ok(m) => m,
            Err(_) if allow_truncated => break,
            Err(e) => return Err(value_error(format!("{path}: {e}"))),
        };
        let topic = &message.channel.topic;
        if !channels.contains_key(topic) {
            let ch = &message.channel;
            if ch.message_encoding != "cdr" {
                return Err(value_error(format!(
                    "{path}: channel `{topic}` has message encoding `{}`, expected `cdr`",
                    ch.message_encoding
                )));
            }
            let schema = ch
                .schema
                .as_ref()
                .ok_or_else(|| value_error(format!("{path}: channel `{topic}` has no schema")))?;
            if is_standard_ros2(&schema.name) {
                continue;
            }
            let text = String::from_utf8_lossy(&schema.data);
            let fields = parse_schema(&text)
                .map_err(|e| value_error(format!("{path}: schema `{}`: {e}", schema.name)))?;
            let columns = fields.iter().map(|f| Column::new(f.scalar)).collect();
            channels.insert(
                topic.clone(),
                Channel {
                    fields,
                    columns,
                    log_time: Vec::new(),
                },
            );
        }
        let Some(channel) = channels.get_mut(topic) else {
            continue; // a standard ROS 2 channel
        };
        channel
            .decode(&message.data, message.log_time)
            .map_err(|e| value_error(format!("{path}: channel `{topic}`: {e}")))?;
    }
    let out = PyDict::new(py);
    for (topic, channel) in channels {
        out.set_item(topic, channel.into_dict(py)?)?;
    }
    Ok(out)
}

/// The standard ROS 2 messages `pbd-ctrl` adds for Foxglove (`JointState`, `TFMessage`,
/// `WrenchStamped`, `MarkerArray`, `String`): variable-length and nested, they are left to
/// ROS 2 tools; the same numbers are on the `/pbd/...` channels.
fn is_standard_ros2(schema_name: &str) -> bool {
    [
        "sensor_msgs/",
        "tf2_msgs/",
        "geometry_msgs/",
        "std_msgs/",
        "visualization_msgs/",
    ]
    .iter()
    .any(|p| schema_name.starts_with(p))
}

pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "log")?;
    m.add_function(wrap_pyfunction!(read_mcap, &m)?)?;
    parent.add_submodule(&m)?;
    Ok(())
}

//! Result files: `trajectory.csv`, `velocity.csv`, `energy.csv` (streamed as the run
//! goes) and `summary.json` (written atomically at the start and at the end).
//!
//! Floats are written in their shortest round-trip form ([`write_float`]: the text of
//! Rust's `{:?}`), so every value reads back bit-exact. Rows are handed to the operating
//! system every [`FLUSH_INTERVAL`] of wall time, and at the end of a run whatever stopped
//! it, so a killed run loses at most that much and a torn last line (which `--resume`
//! cuts off).

use crate::analysis::{Energies, Equilibrium, StabilityLimit};
use crate::integrate::{Method, State};
use crate::io::scenario::Scenario;
use crate::network::Network;
use crate::physics::contact::Contact;
use crate::simulate::{Frame, FrameSink, RunError, RunOutcome};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Name of the positions file.
pub const TRAJECTORY_FILE: &str = "trajectory.csv";
/// Name of the velocities file.
pub const VELOCITY_FILE: &str = "velocity.csv";
/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";

/// Name of the energies file.
pub const ENERGY_FILE: &str = "energy.csv";

/// Wall time between flushes of the streamed files: a `kill -9` loses at most the rows
/// of this long (and a torn last line). A frame that comes this long after the one
/// before it is flushed at once, so slow steps never leave a frame unwritten for long.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(100);

/// When a streamed file is next due to be flushed.
#[derive(Debug)]
struct FlushClock {
    last_flush: Instant,
    last_row: Instant,
}

impl FlushClock {
    fn new() -> Self {
        let now = Instant::now();
        Self {
            last_flush: now,
            last_row: now,
        }
    }

    /// A row was written now: is it time to flush? (Then the clock restarts.)
    fn due(&mut self) -> bool {
        let now = Instant::now();
        let due = now.duration_since(self.last_flush) >= FLUSH_INTERVAL
            || now.duration_since(self.last_row) >= FLUSH_INTERVAL;
        self.last_row = now;
        if due {
            self.last_flush = now;
        }
        due
    }
}

/// Appends `value` to `out` in its shortest round-trip form, the same text as Rust's
/// `{:?}` (`0.1`, `100.0`, `-0.0`, `1e-5`, `1.5e16`, `NaN`, `inf`), without an
/// intermediate `String`: it reads back bit-exact with `str::parse::<f64>` or NumPy.
///
/// zmij writes the digits, about 5× faster than `{:?}`, where its text is the same:
/// everywhere but `1e-5 ≤ |x| < 1e-4` (zmij writes `0.00001`), `|x| ≥ 1e15` (`1e+16`,
/// and ties below), and a value exactly halfway between two 17-digit decimals, where zmij
/// rounds the last digit to even and `{:?}` up. Those few take `{:?}` itself.
pub fn write_float(out: &mut Vec<u8>, value: f64) {
    // Zero, the commonest number of all (a network at rest, a held node's velocity).
    if value == 0.0 {
        out.extend_from_slice(if value.is_sign_negative() {
            b"-0.0"
        } else {
            b"0.0"
        });
        return;
    }
    let magnitude = value.abs();
    if magnitude >= 1e15 || (1e-5..1e-4).contains(&magnitude) || may_be_a_tie(value) {
        let _ = write!(out, "{value:?}");
        return;
    }
    out.extend_from_slice(zmij::Buffer::new().format(value).as_bytes());
}

/// Whether the exact decimal expansion of `value` could be as short as 18 significant
/// digits, so that its shortest round-trip text could be a tie between two 17-digit
/// decimals. `value = m · 2^e` with `m` odd and `e < 0` is `m · 5^(−e) / 10^(−e)`, of
/// `digits(m · 5^(−e))` significant digits: only values with few significant bits (0.5,
/// 1866680.71337890625) qualify, never a typical result of arithmetic.
fn may_be_a_tie(value: f64) -> bool {
    const LOG10_2: f64 = std::f64::consts::LOG10_2;
    const LOG10_5: f64 = 1.0 - std::f64::consts::LOG10_2;
    let bits = value.to_bits();
    let biased_exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (significand, exponent) = if biased_exponent == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, biased_exponent - 1075)
    };
    if significand == 0 {
        return false; // ±0
    }
    let zeros = significand.trailing_zeros();
    let (odd, exponent) = (significand >> zeros, exponent + zeros as i32);
    if exponent >= 0 {
        return false; // an integer below 1e15: exact in at most 15 digits
    }
    let bit_length = f64::from(64 - odd.leading_zeros());
    bit_length * LOG10_2 + f64::from(-exponent) * LOG10_5 < 19.0
}

/// Flushes of frame files so far, in this process: an [`EnergyWriter`] flushes at its next
/// row after one, so that the files on disk end at the same frame. (Counting another
/// run's flushes too only makes a flush early, never late.)
static FRAME_FLUSHES: AtomicUsize = AtomicUsize::new(0);

/// One CSV file of float rows, `t` first. A row is formatted, then pushed whole: the
/// caller flushes first where it would not fit the buffer, so the file never holds a row
/// that the others do not (except a torn one from a crash mid-write).
#[derive(Debug)]
struct CsvFile {
    out: BufWriter<File>,
    row: Vec<u8>,
}

impl CsvFile {
    fn create(path: &Path, header: &str) -> io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 16, super::folder::create(path)?);
        out.write_all(header.as_bytes())?;
        out.write_all(b"\n")?;
        out.flush()?;
        Ok(Self {
            out,
            row: Vec::new(),
        })
    }

    /// Opens an existing file to append rows to.
    fn append(path: &Path) -> io::Result<Self> {
        let file = super::folder::append(path)?;
        Ok(Self {
            out: BufWriter::with_capacity(1 << 16, file),
            row: Vec::new(),
        })
    }

    /// Formats one row, to be pushed by [`push`](Self::push).
    fn format(&mut self, time: f64, values: impl IntoIterator<Item = f64>) {
        self.row.clear();
        write_float(&mut self.row, time);
        for v in values {
            self.row.push(b',');
            write_float(&mut self.row, v);
        }
        self.row.push(b'\n');
    }

    /// Whether the formatted row fits the buffer without writing part of it through.
    fn fits(&self) -> bool {
        self.out.buffer().len() + self.row.len() <= self.out.capacity()
    }

    fn push(&mut self) -> io::Result<()> {
        self.out.write_all(&self.row)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// A CSV file written beside the frame files (`energy.csv`, `reactions.csv`,
/// `contacts.csv`): whole rows only, flushed every [`FLUSH_INTERVAL`] and at its next row
/// after the frame files were flushed, so that the files on disk end at the same frame.
#[derive(Debug)]
struct SideFile {
    file: CsvFile,
    clock: FlushClock,
    /// [`FRAME_FLUSHES`] at this file's last flush.
    frame_flushes: usize,
}

impl SideFile {
    fn new(file: CsvFile) -> Self {
        Self {
            file,
            clock: FlushClock::new(),
            frame_flushes: FRAME_FLUSHES.load(Ordering::Relaxed),
        }
    }

    /// Creates `path` with its header line.
    fn create(path: &Path, header: &str) -> io::Result<Self> {
        CsvFile::create(path, header).map(Self::new)
    }

    /// Opens `path` (already cut to the resumed frames) to append rows to.
    fn append(path: &Path) -> io::Result<Self> {
        CsvFile::append(path).map(Self::new)
    }

    /// Writes the row `time, values…`: flushed first where it would not fit the buffer,
    /// and after it when the clock or a frame flush says so.
    fn row(&mut self, time: f64, values: impl IntoIterator<Item = f64>) -> io::Result<()> {
        self.file.format(time, values);
        if !self.file.fits() {
            self.flush()?;
        }
        self.file.push()?;
        if self.clock.due() || FRAME_FLUSHES.load(Ordering::Relaxed) != self.frame_flushes {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.frame_flushes = FRAME_FLUSHES.load(Ordering::Relaxed);
        self.file.flush()
    }
}

/// How `trajectory` and `velocity` are written.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default, serde::Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutputFormat {
    /// `trajectory.csv`, `velocity.csv`: text, shortest round-trip floats.
    #[default]
    Csv,
    /// `trajectory.npy`, `velocity.npy`: 2-D little-endian float64 arrays (NumPy
    /// `np.load`), the same columns as the CSV files.
    Npy,
}

impl std::str::FromStr for OutputFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "csv" => Ok(Self::Csv),
            "npy" => Ok(Self::Npy),
            _ => Err(format!("`{s}`: expected csv or npy")),
        }
    }
}

/// Name of the positions file in NPY format.
pub const TRAJECTORY_NPY: &str = "trajectory.npy";
/// Name of the velocities file in NPY format.
pub const VELOCITY_NPY: &str = "velocity.npy";

/// The column names of `trajectory` (`prefix` "") or `velocity` (`prefix` "v"), comma
/// separated, for all `nodes` nodes.
pub fn header(dim: usize, nodes: usize, prefix: &str) -> String {
    header_for(dim, &(0..nodes).collect::<Vec<_>>(), prefix)
}

pub(crate) fn header_for(dim: usize, nodes: &[usize], prefix: &str) -> String {
    // One node's names (`,x12,y12,z12`) are put together in a small buffer by fixed-size
    // copies (each piece copied at its longest, the next one written over the rest) and
    // appended at once; the number of the next node in order is the last one's decimal
    // digits counted up. 10⁵ nodes: 10⁵ appends, no division.
    const PREFIX_BYTES: usize = 8;
    const NUMBER_BYTES: usize = 20;
    const PIECE: usize = 2 + PREFIX_BYTES + NUMBER_BYTES;
    if prefix.len() > PREFIX_BYTES || dim > 3 {
        return header_piece_by_piece(dim, nodes, prefix);
    }
    let axes = &[b'x', b'y', b'z'][..dim];
    let mut prefix_bytes = [0; PREFIX_BYTES];
    prefix_bytes[..prefix.len()].copy_from_slice(prefix.as_bytes());
    let mut h = Vec::with_capacity(1 + nodes.len() * dim * (prefix.len() + 9));
    h.push(b't');
    let mut names = [0; 3 * PIECE];
    // The decimal digits of `last`, left-aligned, and how many.
    let (mut number, mut digits) = ([0; NUMBER_BYTES], 0);
    let mut last = None;
    for &n in nodes {
        if last.is_some_and(|last: usize| last.checked_add(1) == Some(n)) {
            count_up(&mut number, &mut digits);
        } else {
            digits = decimal(n, &mut number);
        }
        last = Some(n);
        let mut length = 0;
        for &axis in axes {
            names[length] = b',';
            names[length + 1..][..PREFIX_BYTES].copy_from_slice(&prefix_bytes);
            length += 1 + prefix.len();
            names[length] = axis;
            names[length + 1..][..NUMBER_BYTES].copy_from_slice(&number);
            length += 1 + digits;
        }
        h.extend_from_slice(&names[..length]);
    }
    String::from_utf8(h).expect("ASCII names")
}

/// Writes `n` in decimal, left-aligned, into `number`; returns the number of digits.
fn decimal(mut n: usize, number: &mut [u8; 20]) -> usize {
    let mut reversed = [0; 20];
    let mut digits = 0;
    loop {
        reversed[digits] = b'0' + (n % 10) as u8;
        digits += 1;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    for k in 0..digits {
        number[k] = reversed[digits - 1 - k];
    }
    digits
}

/// Adds one to the decimal number of `digits` digits, left-aligned in `number`.
fn count_up(number: &mut [u8; 20], digits: &mut usize) {
    let mut k = *digits;
    while k > 0 {
        k -= 1;
        if number[k] != b'9' {
            number[k] += 1;
            return;
        }
        number[k] = b'0';
    }
    // All nines: one digit more, `1` then zeros (below `usize::MAX`, at most 20 digits).
    number[0] = b'1';
    number[*digits] = b'0';
    *digits += 1;
}

/// [`header_for`] put together piece by piece: for a long prefix, and what the tests
/// compare it with.
fn header_piece_by_piece(dim: usize, nodes: &[usize], prefix: &str) -> String {
    let mut h = String::from("t");
    for &n in nodes {
        for axis in &["x", "y", "z"][..dim] {
            h.push_str(&format!(",{prefix}{axis}{n}"));
        }
    }
    h
}

/// An NPY file of float64 rows whose header's row count is kept up to date.
#[derive(Debug)]
struct NpyFile {
    out: BufWriter<File>,
    columns: usize,
    rows: u64,
    bytes: Vec<u8>,
}

/// NPY header bytes (magic, version 1.0, length, dictionary, padding to 64 bytes) for
/// `rows × columns` float64. The row count has a fixed width so the header can be
/// rewritten in place as rows are added.
fn npy_header(rows: u64, columns: usize) -> Vec<u8> {
    let dict =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows:>20}, {columns}), }}");
    let unpadded = 10 + dict.len() + 1;
    let padded = unpadded.div_ceil(64) * 64;
    let mut header = b"\x93NUMPY\x01\x00".to_vec();
    header.extend_from_slice(&((padded - 10) as u16).to_le_bytes());
    header.extend_from_slice(dict.as_bytes());
    header.resize(padded - 1, b' ');
    header.push(b'\n');
    header
}

impl NpyFile {
    fn create(path: &Path, columns: usize) -> io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 16, super::folder::create(path)?);
        out.write_all(&npy_header(0, columns))?;
        out.flush()?;
        Ok(Self {
            out,
            columns,
            rows: 0,
            bytes: Vec::new(),
        })
    }

    /// Formats one row, to be pushed by [`push`](Self::push).
    fn format(&mut self, time: f64, values: impl IntoIterator<Item = f64>) {
        self.bytes.clear();
        for v in std::iter::once(time).chain(values) {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        debug_assert_eq!(self.bytes.len(), 8 * self.columns);
    }

    /// Whether the formatted row fits the buffer without writing part of it through.
    fn fits(&self) -> bool {
        self.out.buffer().len() + self.bytes.len() <= self.out.capacity()
    }

    fn push(&mut self) -> io::Result<()> {
        self.out.write_all(&self.bytes)?;
        self.rows += 1;
        Ok(())
    }

    /// Writes the buffered rows, then the header with their count.
    fn flush(&mut self) -> io::Result<()> {
        use std::io::{Seek, SeekFrom};
        self.out.flush()?;
        let file = self.out.get_mut();
        file.seek(SeekFrom::Start(0))?;
        file.write_all(&npy_header(self.rows, self.columns))?;
        file.seek(SeekFrom::End(0))?;
        Ok(())
    }
}

/// One of the two frame files.
#[derive(Debug)]
enum Table {
    Csv(CsvFile),
    Npy(NpyFile),
}

impl Table {
    fn format(&mut self, time: f64, values: impl IntoIterator<Item = f64>) {
        match self {
            Table::Csv(f) => f.format(time, values),
            Table::Npy(f) => f.format(time, values),
        }
    }

    fn fits(&self) -> bool {
        match self {
            Table::Csv(f) => f.fits(),
            Table::Npy(f) => f.fits(),
        }
    }

    fn push(&mut self) -> io::Result<()> {
        match self {
            Table::Csv(f) => f.push(),
            Table::Npy(f) => f.push(),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Table::Csv(f) => f.flush(),
            Table::Npy(f) => f.flush(),
        }
    }
}

/// The rows a [`FrameWriter`] wrote to its trajectory file, kept in memory while they are
/// few ([`FrameWriter::keep_rows`]): the pictures drawn right after the run take them from
/// here instead of reading and parsing the file back (the same numbers: every value is
/// written in its shortest round-trip form).
#[derive(Debug, Clone)]
pub struct KeptFrames {
    /// 2 or 3.
    pub dim: usize,
    /// The nodes of the file's columns, in order.
    pub nodes: Vec<usize>,
    /// Every row written: the time, then the nodes' coordinates (m); row after row.
    pub values: Vec<f64>,
    /// At most this many numbers are kept; a run that writes more keeps none.
    limit: usize,
}

/// Streams kept frames to `trajectory` and `velocity` files (CSV or NPY), for every node
/// or for chosen ones, flushed every [`FLUSH_INTERVAL`], by [`flush`](Self::flush) and
/// when dropped.
#[derive(Debug)]
pub struct FrameWriter {
    trajectory: Table,
    velocity: Table,
    /// The DOFs written, when not all of them.
    dofs: Option<Vec<usize>>,
    clock: FlushClock,
    /// The trajectory's rows, once [`keep_rows`](Self::keep_rows) asks for them.
    kept: Option<KeptFrames>,
}

impl FrameWriter {
    /// Creates `dir` if needed and both files in it, with their headers; `nodes` limits
    /// the columns to those nodes (all when `None`).
    pub fn create(
        dir: &Path,
        dim: usize,
        node_count: usize,
        format: OutputFormat,
        nodes: Option<&[usize]>,
    ) -> io::Result<Self> {
        super::folder::create_dir(dir)?;
        let all: Vec<usize> = (0..node_count).collect();
        let chosen = nodes.unwrap_or(&all);
        let columns = 1 + dim * chosen.len();
        let table = |csv: &str, npy: &str, prefix: &str| -> io::Result<Table> {
            Ok(match format {
                OutputFormat::Csv => Table::Csv(CsvFile::create(
                    &dir.join(csv),
                    &header_for(dim, chosen, prefix),
                )?),
                OutputFormat::Npy => Table::Npy(NpyFile::create(&dir.join(npy), columns)?),
            })
        };
        Ok(Self {
            trajectory: table(TRAJECTORY_FILE, TRAJECTORY_NPY, "")?,
            velocity: table(VELOCITY_FILE, VELOCITY_NPY, "v")?,
            dofs: nodes.map(|n| n.iter().flat_map(|&k| k * dim..(k + 1) * dim).collect()),
            clock: FlushClock::new(),
            kept: None,
        })
    }

    /// Keeps the trajectory's rows from here on in memory too, up to `limit` numbers
    /// (none once a row would pass it), for [`take_kept`](Self::take_kept); `dim` and
    /// `nodes` are the file's, as created.
    pub fn keep_rows(&mut self, limit: usize, dim: usize, nodes: Vec<usize>) {
        self.kept = Some(KeptFrames {
            dim,
            nodes,
            values: Vec::new(),
            limit,
        });
    }

    /// The rows kept since [`keep_rows`](Self::keep_rows): every row written, or `None`.
    pub fn take_kept(&mut self) -> Option<KeptFrames> {
        self.kept.take()
    }

    /// Opens both CSV files in `dir` to append frames of every node (a resumed run).
    pub fn append(dir: &Path) -> io::Result<Self> {
        Ok(Self {
            trajectory: Table::Csv(CsvFile::append(&dir.join(TRAJECTORY_FILE))?),
            velocity: Table::Csv(CsvFile::append(&dir.join(VELOCITY_FILE))?),
            dofs: None,
            clock: FlushClock::new(),
            kept: None,
        })
    }

    /// Flushes both files (and so, at its next row, the energy file).
    pub fn flush(&mut self) -> io::Result<()> {
        FRAME_FLUSHES.fetch_add(1, Ordering::Relaxed);
        self.trajectory.flush()?;
        self.velocity.flush()
    }
}

impl FrameSink for FrameWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let state = frame.state;
        match &self.dofs {
            None => {
                self.trajectory
                    .format(state.time, state.positions.iter().copied());
                self.velocity
                    .format(state.time, state.velocities.iter().copied());
            }
            Some(dofs) => {
                self.trajectory
                    .format(state.time, dofs.iter().map(|&d| state.positions[d]));
                self.velocity
                    .format(state.time, dofs.iter().map(|&d| state.velocities[d]));
            }
        }
        // Whole frames only: flush before a row would spill out of its buffer.
        if !(self.trajectory.fits() && self.velocity.fits()) {
            self.flush()?;
        }
        self.trajectory.push()?;
        self.velocity.push()?;
        if let Some(kept) = &mut self.kept {
            let width = 1 + self.dofs.as_ref().map_or(state.positions.len(), Vec::len);
            if kept.values.len() + width > kept.limit {
                self.kept = None;
            } else {
                kept.values.push(state.time);
                match &self.dofs {
                    None => kept.values.extend_from_slice(&state.positions),
                    Some(dofs) => kept.values.extend(dofs.iter().map(|&d| state.positions[d])),
                }
            }
        }
        if self.clock.due() {
            self.flush()?;
        }
        Ok(())
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Streams the energies of kept frames to `energy.csv` (the columns of
/// [`EnergyColumns`]) and keeps the figures `summary.json` reports.
#[derive(Debug)]
pub struct EnergyWriter {
    file: SideFile,
    columns: EnergyColumns,
    /// The obstacles' terms, for the barrier energy (runs with obstacles).
    contact: Option<Contact>,
    /// The figures of the frames written so far; `None` before the first.
    history: Option<EnergyHistory>,
}

/// The columns of `energy.csv`: `t,kinetic,elastic,gravity,total`, then `dissipated`
/// when damping is on, `external` and `supports` with loads or moving supports,
/// `actuation` when springs are actuated, `fracture` when springs can break, and
/// `contact` and `friction` with obstacles (a run that uses none of these writes the same
/// file as before them).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct EnergyColumns {
    /// `dissipated`: the energy removed by damping (J).
    pub dissipated: bool,
    /// `external` and `supports`: the work the nodal loads and the moving supports did
    /// (J), with `[[load]]` or `[[motion]]`.
    pub work: bool,
    /// `actuation`: the work the actuators did (J).
    pub actuation: bool,
    /// `fracture`: the elastic energy broken springs held when they broke (J).
    pub fracture: bool,
    /// `contact` and `friction`: the barrier energy at the frame and the work friction
    /// took out so far (J), with `[[obstacle]]`.
    pub contact: bool,
    /// `stiffening`: the work the raises of an adaptive barrier stiffness did so far (J),
    /// with `[[obstacle]]` and the automatic `κ`.
    pub stiffening: bool,
}

impl EnergyColumns {
    /// The columns of `scenario`'s `energy.csv`.
    pub fn of(scenario: &Scenario) -> Self {
        Self {
            dissipated: scenario.integrator.damping > 0.0,
            work: !(scenario.load.is_empty() && scenario.motion.is_empty()),
            actuation: !scenario.actuator.is_empty(),
            fracture: scenario.break_strain.is_some(),
            contact: !scenario.obstacle.is_empty(),
            stiffening: crate::io::obstacles::adapts_stiffness(scenario),
        }
    }

    /// The optional columns in file order, each with whether it is written.
    fn optional(&self) -> [(&'static str, bool); 8] {
        [
            ("dissipated", self.dissipated),
            ("external", self.work),
            ("supports", self.work),
            ("actuation", self.actuation),
            ("fracture", self.fracture),
            ("contact", self.contact),
            ("friction", self.contact),
            ("stiffening", self.stiffening),
        ]
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        let mut header = String::from("t,kinetic,elastic,gravity,total");
        for (name, _) in self.optional().iter().filter(|(_, on)| *on) {
            header.push(',');
            header.push_str(name);
        }
        header
    }

    /// Values per row, `t` included.
    pub fn count(&self) -> usize {
        5 + self.optional().iter().filter(|(_, on)| *on).count()
    }

    /// The values of a row after `t`, in the header's order (J).
    pub fn values(&self, e: &Energies) -> impl Iterator<Item = f64> {
        let optional = [
            e.dissipated,
            e.external,
            e.supports,
            e.actuation,
            e.fracture,
            e.contact,
            e.friction,
            e.stiffening,
        ];
        let on = self.optional().map(|(_, on)| on);
        [e.kinetic, e.elastic, e.gravity, e.total()]
            .into_iter()
            .chain(
                optional
                    .into_iter()
                    .zip(on)
                    .filter_map(|(value, on)| on.then_some(value)),
            )
    }

    /// The energies of a row read back (`row[0]` is `t`); absent columns are 0.
    pub fn energies(&self, row: &[f64]) -> Energies {
        let mut next = row.iter().skip(5).copied();
        let mut take = |on: bool| if on { next.next().unwrap_or(0.0) } else { 0.0 };
        Energies {
            kinetic: row[1],
            elastic: row[2],
            gravity: row[3],
            dissipated: take(self.dissipated),
            external: take(self.work),
            supports: take(self.work),
            actuation: take(self.actuation),
            fracture: take(self.fracture),
            contact: take(self.contact),
            friction: take(self.contact),
            stiffening: take(self.stiffening),
        }
    }
}

impl EnergyWriter {
    /// Creates `dir/energy.csv` with `columns`.
    pub fn create(dir: &Path, columns: EnergyColumns) -> io::Result<Self> {
        super::folder::create_dir(dir)?;
        Ok(Self {
            file: SideFile::create(&dir.join(ENERGY_FILE), &columns.header())?,
            columns,
            contact: None,
            history: None,
        })
    }

    /// Opens `dir/energy.csv` to append to, with the figures of the rows it holds.
    pub fn append(dir: &Path, columns: EnergyColumns, history: &EnergyHistory) -> io::Result<Self> {
        Ok(Self {
            file: SideFile::append(&dir.join(ENERGY_FILE))?,
            columns,
            contact: None,
            history: Some(*history),
        })
    }

    /// Measures the barrier energy of `contact`'s obstacles (the `contact` column).
    pub fn with_contact(mut self, contact: Option<Contact>) -> Self {
        self.contact = contact;
        self
    }

    /// Flushes the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }

    /// The figures of the rows written so far (zeros before the first).
    pub fn history(&self) -> EnergyHistory {
        self.history
            .unwrap_or_else(|| EnergyHistory::starting(self.columns, Energies::default()))
    }
}

impl FrameSink for EnergyWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let state = frame.state;
        let e = Energies::with_contact(frame.network, state, self.contact.as_ref());
        EnergyHistory::push(&mut self.history, self.columns, e);
        self.file.row(state.time, self.columns.values(&e))
    }
}

impl Drop for EnergyWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Name of the reaction forces file.
pub const REACTIONS_FILE: &str = "reactions.csv";

/// The columns of `reactions.csv`: `t`, then `rx0, ry0, …` for each prescribed DOF in
/// DOF order (named by axis and node).
pub fn reactions_header(network: &Network) -> String {
    let dim = network.dim();
    let mut header = String::from("t");
    for &dof in network.loading().support_dofs() {
        header.push_str(&format!(",r{}{}", ["x", "y", "z"][dof % dim], dof / dim));
    }
    header
}

/// Streams the reaction forces at the prescribed DOFs of kept frames to
/// `reactions.csv` ([`crate::physics::loads`]: `R = ∇E(x) − f_ext(t)`, N).
#[derive(Debug)]
pub struct ReactionWriter {
    file: SideFile,
    reactions: Vec<f64>,
}

impl ReactionWriter {
    /// Creates `dir/reactions.csv` for `network`.
    pub fn create(dir: &Path, network: &Network) -> io::Result<Self> {
        let file = SideFile::create(&dir.join(REACTIONS_FILE), &reactions_header(network))?;
        Ok(Self::with(network, file))
    }

    /// Opens `dir/reactions.csv` to append to.
    pub fn append(dir: &Path, network: &Network) -> io::Result<Self> {
        Ok(Self::with(
            network,
            SideFile::append(&dir.join(REACTIONS_FILE))?,
        ))
    }

    fn with(network: &Network, file: SideFile) -> Self {
        Self {
            file,
            reactions: vec![0.0; network.loading().support_dofs().len()],
        }
    }

    /// Flushes the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl FrameSink for ReactionWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let (state, network) = (frame.state, frame.network);
        network.loading().reactions_into(
            network,
            crate::physics::loads::When::At(state.time),
            &state.positions,
            &mut self.reactions,
        );
        self.file.row(state.time, self.reactions.iter().copied())
    }
}

impl Drop for ReactionWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Name of the file of the work done on the network, written when `energy.csv` is not.
pub const WORK_FILE: &str = "work.csv";

/// Its header: the work columns of `energy.csv`.
pub const WORK_HEADER: &str = "t,external,supports,actuation";

/// Streams the work the loads, the moving supports and the actuators did on the network
/// since `t = 0` (J) at each kept frame to `work.csv`, for a run that does work but keeps
/// no `energy.csv`: it is part of the state (the divergence check counts it), so a
/// resumed run reads it back from here ([`crate::io::resume`]).
#[derive(Debug)]
pub struct WorkWriter {
    file: SideFile,
}

impl WorkWriter {
    /// Creates `dir/work.csv` with its header.
    pub fn create(dir: &Path) -> io::Result<Self> {
        let file = SideFile::create(&dir.join(WORK_FILE), WORK_HEADER)?;
        Ok(Self { file })
    }

    /// Opens `dir/work.csv` (cut to the resumed frames) to append to.
    pub fn append(dir: &Path) -> io::Result<Self> {
        let file = SideFile::append(&dir.join(WORK_FILE))?;
        Ok(Self { file })
    }

    /// Flushes the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl FrameSink for WorkWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let state = frame.state;
        let work = [state.load_work, state.support_work, state.actuation];
        self.file.row(state.time, work)
    }
}

impl Drop for WorkWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// The reaction forces at the end of a run, in `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReactionsSummary {
    /// The time (s); absent for `static`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The reaction at each prescribed DOF, in DOF order.
    pub forces: Vec<ReactionForce>,
    /// Their sum along each axis (N).
    pub sum: Vec<f64>,
}

/// One reaction force.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReactionForce {
    /// The node (0-based).
    pub node: usize,
    /// The axis: `x`, `y` or `z`.
    pub dof: String,
    /// The force the support exerts on the network along it (N).
    pub force: f64,
}

impl ReactionsSummary {
    /// The reactions of `network` at positions `x` and `when`.
    pub fn of(network: &Network, when: crate::physics::loads::When, x: &[f64]) -> Self {
        let loading = network.loading();
        let dim = network.dim();
        let mut forces = vec![0.0; loading.support_dofs().len()];
        loading.reactions_into(network, when, x, &mut forces);
        let mut sum = vec![0.0; dim];
        for (&dof, &force) in loading.support_dofs().iter().zip(&forces) {
            sum[dof % dim] += force;
        }
        Self {
            t: match when {
                crate::physics::loads::When::At(t) => Some(t),
                crate::physics::loads::When::End => None,
            },
            forces: loading
                .support_dofs()
                .iter()
                .zip(forces)
                .map(|(&dof, force)| ReactionForce {
                    node: dof / dim,
                    dof: ["x", "y", "z"][dof % dim].into(),
                    force,
                })
                .collect(),
            sum,
        }
    }
}

/// The file of per-obstacle contact totals.
pub const CONTACTS_FILE: &str = "contacts.csv";

/// The columns of `contacts.csv`: `t,active0,normal0,friction0,active1,…`, then `kappa`
/// when the barrier stiffness adapts (a run with a fixed `κ` writes the file it wrote
/// before adaptation).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct ContactColumns {
    /// The obstacles (0: no file).
    pub obstacles: usize,
    /// `kappa`: the barrier stiffness `κ` at the frame (J/m²).
    pub kappa: bool,
}

impl ContactColumns {
    /// The columns of `contact`'s file.
    pub fn of(contact: &Contact) -> Self {
        Self {
            obstacles: contact.obstacles().len(),
            kappa: contact.adapts(),
        }
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        let mut header = String::from("t");
        for k in 0..self.obstacles {
            let _ = write!(header, ",active{k},normal{k},friction{k}");
        }
        if self.kappa {
            header.push_str(",kappa");
        }
        header
    }

    /// Values per row, `t` included.
    pub fn count(&self) -> usize {
        1 + 3 * self.obstacles + usize::from(self.kappa)
    }
}

/// The values of `contacts.csv`'s row for `state` after `t`, in the header's order
/// ([`ContactColumns`]), with the run's step `dt` (s) for the friction force
/// ([`Contact::state_loads`]).
pub fn contact_values(contact: &Contact, state: &State, dt: f64) -> impl Iterator<Item = f64> {
    let loads = contact.state_loads(state, dt);
    let kappa = contact.adapts().then(|| contact.stiffness_at(state));
    loads
        .into_iter()
        .flat_map(|l| [l.active as f64, l.normal_force, l.friction_force])
        .chain(kappa)
}

/// Streams `contacts.csv`: per kept frame and obstacle, the number of nodes within `d̂`,
/// the total normal force (N) and the total friction force (N), computed from the frame's
/// state ([`Contact::state_loads`]), and `κ` where it adapts.
#[derive(Debug)]
pub struct ContactWriter {
    contact: Contact,
    dt: f64,
    file: SideFile,
}

impl ContactWriter {
    /// Creates `dir/contacts.csv` for `contact`'s obstacles, with the run's step `dt` (s).
    pub fn create(dir: &Path, contact: Contact, dt: f64) -> io::Result<Self> {
        let header = ContactColumns::of(&contact).header();
        Ok(Self {
            file: SideFile::create(&dir.join(CONTACTS_FILE), &header)?,
            contact,
            dt,
        })
    }

    /// Opens `dir/contacts.csv` (already cut to the resumed frames) to append to.
    pub fn append(dir: &Path, contact: Contact, dt: f64) -> io::Result<Self> {
        Ok(Self {
            file: SideFile::append(&dir.join(CONTACTS_FILE))?,
            contact,
            dt,
        })
    }

    /// Flushes the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl FrameSink for ContactWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let state = frame.state;
        self.file
            .row(state.time, contact_values(&self.contact, state, self.dt))
    }
}

impl Drop for ContactWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// The figures of the rows of `energy.csv` written so far (or read back by a resumed
/// run) that `summary.json` reports.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EnergyHistory {
    /// Its columns.
    pub columns: EnergyColumns,
    /// The first row.
    pub first: Energies,
    /// The last row.
    pub last: Energies,
    /// Largest `|balance − first balance|` over the rows (J), [`Energies::balance`].
    pub max_drift: f64,
    /// Largest work done on the network so far over the rows (J):
    /// `|actuation| + |external| + |supports|` ([`Energies::work_done`]).
    pub max_work: f64,
}

impl EnergyHistory {
    /// The history of one row, `e`.
    pub fn starting(columns: EnergyColumns, e: Energies) -> Self {
        Self {
            columns,
            first: e,
            last: e,
            max_drift: 0.0,
            max_work: e.work_done(),
        }
    }

    /// Adds the row `e` to `history` (started with it if `None`): the one place the
    /// writer, a resumed run and the Python session keep these figures.
    pub fn push(history: &mut Option<Self>, columns: EnergyColumns, e: Energies) {
        let h = history.get_or_insert_with(|| Self::starting(columns, e));
        h.max_drift = h.max_drift.max((e.balance() - h.first.balance()).abs());
        h.max_work = h.max_work.max(e.work_done());
        h.last = e;
    }
}

/// Newton iteration counts of a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct NewtonCounts {
    /// Over all steps.
    pub total: usize,
    /// Most in one step.
    pub max: usize,
}

/// The state at the end of a run, per node.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct FinalState {
    /// Time (s).
    pub t: f64,
    /// `[[x, y], …]` (m).
    pub positions: NodeRows,
    /// `[[vx, vy], …]` (m/s).
    pub velocities: NodeRows,
}

impl FinalState {
    /// Splits a flat state into per-node rows.
    pub fn from_state(state: &State, dim: usize) -> Self {
        Self {
            t: state.time,
            positions: NodeRows::from_flat(&state.positions, dim),
            velocities: NodeRows::from_flat(&state.velocities, dim),
        }
    }

    /// `network` at rest in its initial positions, at `t = 0`: the state of a run
    /// stopped before its first step.
    pub fn at_rest(network: &Network) -> Self {
        Self::from_state(&State::at_rest(network), network.dim())
    }
}

/// One row of `dim` numbers per node, `[[x, y], …]` in JSON, kept flat: one allocation
/// for the whole network instead of one per node (a summary of 10⁵ nodes is cloned,
/// written and dropped several times a run). Written exactly as a `Vec<Vec<f64>>`;
/// reading needs every row to be as long as the first.
#[derive(Clone, Debug, Default)]
pub struct NodeRows {
    /// Numbers per row (0 when there are none).
    dim: usize,
    /// The rows, one after the other.
    values: Vec<f64>,
}

impl NodeRows {
    /// The rows of `values`, `dim` numbers each (a last, shorter row is left out).
    pub fn from_flat(values: &[f64], dim: usize) -> Self {
        let rows = values.len().checked_div(dim).unwrap_or(0);
        Self {
            dim: if rows == 0 { 0 } else { dim },
            values: values[..rows * dim].to_vec(),
        }
    }

    /// The number of rows (nodes).
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The rows in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, f64> {
        // `max(1)`: no rows at all when `dim` is 0 (then `values` is empty).
        self.values.chunks_exact(self.dim.max(1))
    }

    /// All numbers, row after row: `[x0, y0, x1, y1, …]`.
    pub fn flat(&self) -> &[f64] {
        &self.values
    }
}

impl PartialEq for NodeRows {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl std::ops::Index<usize> for NodeRows {
    type Output = [f64];
    fn index(&self, row: usize) -> &[f64] {
        &self.values[row * self.dim..(row + 1) * self.dim]
    }
}

impl<'a> IntoIterator for &'a NodeRows {
    type Item = &'a [f64];
    type IntoIter = std::slice::ChunksExact<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Row by row, as owned rows (for callers that took the rows apart as a `Vec<Vec<f64>>`).
impl IntoIterator for NodeRows {
    type Item = Vec<f64>;
    type IntoIter = std::vec::IntoIter<Vec<f64>>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
            .map(<[f64]>::to_vec)
            .collect::<Vec<_>>()
            .into_iter()
    }
}

impl Serialize for NodeRows {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        // The calls a `Vec<Vec<f64>>` makes, so the same text.
        serializer.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for NodeRows {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::{DeserializeSeed, Error, SeqAccess, Visitor};
        struct Rows;
        /// Appends one row's numbers to the flat values.
        struct Row<'v>(&'v mut Vec<f64>);
        impl<'de> DeserializeSeed<'de> for Row<'_> {
            type Value = ();
            fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
                d.deserialize_seq(self)
            }
        }
        impl<'de> Visitor<'de> for Row<'_> {
            type Value = ();
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
                while let Some(v) = seq.next_element::<f64>()? {
                    self.0.push(v);
                }
                Ok(())
            }
        }
        impl<'de> Visitor<'de> for Rows {
            type Value = NodeRows;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of rows of numbers, one row per node")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<NodeRows, A::Error> {
                let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0) * 2);
                let (mut dim, mut rows) = (0, 0);
                loop {
                    let before = values.len();
                    if seq.next_element_seed(Row(&mut values))?.is_none() {
                        break;
                    }
                    let length = values.len() - before;
                    if rows == 0 {
                        dim = length;
                    }
                    if length != dim || length == 0 {
                        return Err(A::Error::custom(format!(
                            "node {rows} has {length} numbers, node 0 has {dim}: every node \
                             needs one per axis"
                        )));
                    }
                    rows += 1;
                }
                let rows = NodeRows { dim, values };
                Ok(rows)
            }
        }
        deserializer.deserialize_seq(Rows)
    }
}

/// Where a run stands: `summary.json`'s `"status"`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Written when the run starts; still so if the process died.
    Running,
    /// Reached its end (or the equilibrium).
    Completed,
    /// Stopped by an error; everything before it is on disk.
    Failed,
    /// Stopped by SIGINT or SIGTERM; `--resume` continues it.
    Interrupted,
}

impl RunStatus {
    /// The name in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Completed => "completed",
            Self::Failed => "failed",
            Self::Interrupted => "interrupted",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `summary.json`: written by the runner, read back by `plot`, `animate`, `compare` and
/// the output-folder checks ([`Summary::read`]). Every field but the first few has a
/// default, so a summary of an older or interrupted run still reads.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// Where the run stands.
    pub status: RunStatus,
    /// Why the run failed, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The scenario's name.
    pub name: String,
    /// The scenario file (absolute), when the run came from one: `springnet plot` reads
    /// the network from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<PathBuf>,
    /// The nodes in the frame files, when not all of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_nodes: Option<Vec<usize>>,
    /// The method.
    pub method: Method,
    /// Time step (s).
    pub dt: f64,
    /// End time asked for (s).
    #[serde(default)]
    pub t_end: f64,
    /// Steps completed.
    #[serde(default)]
    pub steps: usize,
    /// Steps planned.
    #[serde(default)]
    pub steps_planned: usize,
    /// Frames in the CSV files.
    #[serde(default)]
    pub frames: usize,
    /// Keep every n-th step.
    #[serde(default = "one")]
    pub output_every: usize,
    /// 2 or 3.
    pub dim: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of springs.
    #[serde(default)]
    pub springs: usize,
    /// Number of free DOFs.
    #[serde(default)]
    pub free_dofs: usize,
    /// Newton tolerance on the 2-norm of the free residual (N).
    #[serde(default)]
    pub tolerance: f64,
    /// Newton iteration limit.
    #[serde(default)]
    pub max_iterations: usize,
    /// Newton iterations.
    #[serde(default)]
    pub newton_iterations: NewtonCounts,
    /// Newmark's β and γ, for `newmark`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub newmark: Option<NewmarkSummary>,
    /// Linear viscous damping (1/s).
    #[serde(default)]
    pub damping: f64,
    /// Wall-clock time of the time loop (s).
    #[serde(default)]
    pub wall_seconds: f64,
    /// `(E_end + dissipated + fracture − actuation − E₀) / (E₀ − E_eq)`: the energy error
    /// of the method, as a share of the energy available above the static equilibrium
    /// (negative: lost). `fracture` and `actuation` are 0 without breaking springs and
    /// actuators; with obstacles `E` includes the barrier energy and `friction` is added
    /// like `dissipated` ([`Energies::balance`]).
    #[serde(default)]
    pub energy_drift: Option<f64>,
    /// `(E₀ − E_end + actuation + external + supports − fracture) / available`: the
    /// share of the available energy ([`EnergySummary::available`]) the run lost by its
    /// end (to numerical damping and to damping). Absent where loads or moving supports
    /// did work but no end reference was found.
    #[serde(default)]
    pub energy_lost_fraction: Option<f64>,
    /// The energy figures behind those two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergySummary>,
    /// The explicit stability limit at t = 0 (explicit methods).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stability_limit: Option<StabilityLimit>,
    /// The equilibrium (`static`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equilibrium: Option<EquilibriumSummary>,
    /// The reaction forces at the end (runs with `[[load]]` or `[[motion]]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reactions: Option<ReactionsSummary>,
    /// Steps that needed halving (time integrators).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub halving: Option<HalvingSummary>,
    /// The contact barrier's reach and stiffness (runs with obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactSummary>,
    /// The springs that broke, in time order (runs with `break_strain`); also in
    /// `broken.csv`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub broken: Option<Vec<crate::physics::fracture::Break>>,
    /// What in the input was accepted but is probably not meant.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Fingerprint of the scenario and its input files; `--resume` and overwriting check it.
    #[serde(default)]
    pub scenario_hash: String,
    /// Fingerprint of the nodes and springs files and the fixed nodes; `springnet plot`
    /// checks it.
    #[serde(default)]
    pub network_hash: String,
    /// Where a resumed run took up (the counts and wall time cover the resumed part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_from: Option<ResumedFrom>,
    /// The last completed state (for `static`, the equilibrium); no nodes in the summary
    /// written when the run starts, which has completed none (its 10⁵ nodes' initial
    /// positions made that summary 15 MB, a fifth of a large run's start-up).
    #[serde(default, rename = "final")]
    pub final_state: FinalState,
    /// springnet's version.
    #[serde(default)]
    pub springnet_version: String,
}

fn one() -> usize {
    1
}

/// Newmark's parameters in a summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NewmarkSummary {
    /// β.
    pub beta: f64,
    /// γ.
    pub gamma: f64,
}

/// The contact barrier of a run with obstacles.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ContactSummary {
    /// `d̂` (m): the barrier acts closer than this.
    pub distance: f64,
    /// `κ` at `t = 0` (J/m²): `[contact] stiffness`, or the one chosen from the force scale.
    pub stiffness: f64,
    /// Whether `κ` adapts (it was chosen): raised where contacts get very close.
    pub adaptive: bool,
    /// `κ` at the last state (J/m²); `stiffness` unless it adapted.
    pub final_stiffness: f64,
}

impl ContactSummary {
    /// `contact`'s barrier, with `κ` at `state`.
    pub fn of(contact: &Contact, state: &State) -> Self {
        let parameters = contact.parameters();
        Self {
            distance: parameters.distance,
            stiffness: parameters.stiffness,
            adaptive: contact.adapts(),
            final_stiffness: contact.stiffness_at(state),
        }
    }
}

/// Energies of a run (J).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EnergySummary {
    /// Total (kinetic + elastic + gravity) at t = 0.
    pub initial: f64,
    /// Total at the last frame.
    pub last: f64,
    /// Removed by damping by the last frame.
    pub dissipated: f64,
    /// Work done by the loads by the last frame (runs with loads or motion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<f64>,
    /// Work done by the moving supports by the last frame (runs with loads or motion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supports: Option<f64>,
    /// Work the actuators did by the last frame (runs with actuators).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuation: Option<f64>,
    /// Held by springs when they broke, by the last frame (runs with `break_strain`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fracture: Option<f64>,
    /// The contact barrier's energy at the last frame (runs with obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<f64>,
    /// Taken out by friction by the last frame (runs with obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Put in by raising the adaptive barrier stiffness by the last frame (runs with
    /// obstacles and the automatic `κ`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffening: Option<f64>,
    /// Potential energy of the static equilibrium reached from the initial positions; of a
    /// driven run (loads, moving supports, actuators or broken springs:
    /// `reference_at_end`), of the network as it is at the end, reached from the last
    /// state, credited with the end's loads' work from there: `E(x_eq) − f·(x_eq −
    /// x_end)`.
    pub equilibrium: Option<f64>,
    /// `initial − equilibrium`; with `reference_at_end`, `initial + actuation +
    /// external + supports − fracture − equilibrium`: the energy above the end's
    /// equilibrium that the run started with and was given.
    pub available: Option<f64>,
    /// Whether `equilibrium` is the end's (a driven run).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reference_at_end: bool,
    /// Largest `|balance − initial balance| / available` over the frames
    /// ([`Energies::balance`]: `total + contact + dissipated + friction + fracture −
    /// actuation − external − supports`).
    pub max_relative_drift: Option<f64>,
    /// Why `equilibrium` is missing, if it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equilibrium_error: Option<String>,
}

/// Where a resumed run started.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ResumedFrom {
    /// The step of the last complete frame.
    pub step: usize,
    /// Its time (s).
    pub t: f64,
    /// Frames on disk then, the initial one included.
    pub frames_kept: usize,
    /// Bytes cut off the files (torn last lines).
    pub bytes_cut: u64,
    /// Whether the summary's counts (`newton_iterations`, `halving`, `wall_seconds`) are
    /// the whole run's, the earlier processes' added ([`Summary::count_earlier`]), or
    /// only the resumed part's: the earlier summary did not count exactly the steps
    /// before this step (a resume from an earlier checkpoint, or after a `kill -9`).
    #[serde(default)]
    pub counts_whole_run: bool,
}

/// Step halving in a summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HalvingSummary {
    /// The most halvings allowed per step.
    pub max_halvings: usize,
    /// Steps that converged only as halved sub-steps.
    pub steps_halved: usize,
    /// The shortest sub-step taken (s); `null` if none was halved.
    pub smallest_dt: Option<f64>,
}

/// A static equilibrium in a summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EquilibriumSummary {
    /// 2-norm of the free residual force (N).
    pub residual_norm: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// Potential energy `E + gravity` (J).
    pub potential_energy: f64,
    /// `[[x, y], …]` (m).
    pub positions: NodeRows,
}

impl Summary {
    /// This summary with its final state's per-node rows left out (its time kept): what
    /// serde_json writes of it, the rows beside it ([`write_summary`]). Every field is
    /// named, so that a new one cannot be left out.
    fn without_rows(&self) -> Self {
        Self {
            status: self.status,
            error: self.error.clone(),
            name: self.name.clone(),
            scenario: self.scenario.clone(),
            output_nodes: self.output_nodes.clone(),
            method: self.method,
            dt: self.dt,
            t_end: self.t_end,
            steps: self.steps,
            steps_planned: self.steps_planned,
            frames: self.frames,
            output_every: self.output_every,
            dim: self.dim,
            nodes: self.nodes,
            springs: self.springs,
            free_dofs: self.free_dofs,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            newton_iterations: self.newton_iterations.clone(),
            newmark: self.newmark.clone(),
            damping: self.damping,
            wall_seconds: self.wall_seconds,
            energy_drift: self.energy_drift,
            energy_lost_fraction: self.energy_lost_fraction,
            energy: self.energy.clone(),
            stability_limit: self.stability_limit,
            equilibrium: self.equilibrium.clone(),
            reactions: self.reactions.clone(),
            halving: self.halving.clone(),
            contact: self.contact.clone(),
            broken: self.broken.clone(),
            warnings: self.warnings.clone(),
            scenario_hash: self.scenario_hash.clone(),
            network_hash: self.network_hash.clone(),
            resumed_from: self.resumed_from.clone(),
            final_state: FinalState {
                t: self.final_state.t,
                positions: NodeRows::default(),
                velocities: NodeRows::default(),
            },
            springnet_version: self.springnet_version.clone(),
        }
    }

    /// The summary of a run about to start: the fields that come from the scenario and
    /// the network alone (`tolerance` is the Newton tolerance the run will use), and no
    /// final state yet.
    pub fn start(scenario: &Scenario, network: &Network, tolerance: f64) -> Self {
        let method = scenario.method();
        Self {
            status: RunStatus::Running,
            error: None,
            name: scenario.name.clone(),
            scenario: scenario
                .origin
                .as_deref()
                .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())),
            output_nodes: scenario.output.nodes.clone(),
            method,
            dt: scenario.dt(),
            t_end: scenario.t_end(),
            steps: 0,
            steps_planned: 0,
            frames: 0,
            output_every: scenario.output.every,
            dim: network.dim(),
            nodes: network.node_count(),
            springs: network.springs().len(),
            free_dofs: network.free_dofs().len(),
            tolerance,
            max_iterations: scenario.integrator.max_iterations,
            newton_iterations: NewtonCounts::default(),
            newmark: (method == Method::Newmark).then_some(NewmarkSummary {
                beta: scenario.integrator.beta,
                gamma: scenario.integrator.gamma,
            }),
            damping: scenario.integrator.damping,
            wall_seconds: 0.0,
            energy_drift: None,
            energy_lost_fraction: None,
            energy: None,
            stability_limit: None,
            equilibrium: None,
            reactions: None,
            halving: None,
            contact: None,
            broken: scenario.break_strain.map(|_| Vec::new()),
            warnings: Vec::new(),
            scenario_hash: String::new(),
            network_hash: String::new(),
            resumed_from: None,
            final_state: FinalState::default(),
            springnet_version: env!("CARGO_PKG_VERSION").into(),
        }
    }

    /// Records how the time loop went; `frames_before` were on disk before it started
    /// (a resumed run), and a step could be halved `max_halvings` times.
    pub fn record(
        &mut self,
        outcome: &RunOutcome,
        frames_before: usize,
        dim: usize,
        max_halvings: usize,
    ) {
        self.status = match &outcome.error {
            None => RunStatus::Completed,
            Some(RunError::Interrupted { .. }) => RunStatus::Interrupted,
            Some(_) => RunStatus::Failed,
        };
        self.error = outcome.error.as_ref().map(ToString::to_string);
        self.steps = outcome.steps_completed;
        self.halving = Some(HalvingSummary {
            max_halvings,
            steps_halved: outcome.steps_halved,
            smallest_dt: outcome.smallest_dt,
        });
        self.frames = frames_before + outcome.frames_written;
        self.newton_iterations = NewtonCounts {
            total: outcome.newton_iterations_total,
            max: outcome.newton_iterations_max,
        };
        self.wall_seconds = outcome.wall_seconds;
        self.final_state = FinalState::from_state(&outcome.final_state, dim);
    }

    /// Adds the counts of the process(es) before a resume, whose summary `earlier` counts
    /// the steps up to the resume point exactly (its `steps` are the resume's step): the
    /// Newton iterations, the halved steps and the wall time are then the whole run's,
    /// as an uninterrupted run's would be (`tests/trust.rs`). A resume of a complete run
    /// takes no step and keeps them as they were.
    pub fn count_earlier(&mut self, earlier: &Summary) {
        self.newton_iterations.total += earlier.newton_iterations.total;
        self.newton_iterations.max = self
            .newton_iterations
            .max
            .max(earlier.newton_iterations.max);
        if let (Some(now), Some(then)) = (&mut self.halving, &earlier.halving) {
            now.steps_halved += then.steps_halved;
            now.smallest_dt = match (now.smallest_dt, then.smallest_dt) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        self.wall_seconds += earlier.wall_seconds;
    }

    /// Records the energy figures: `history` of the rows written, measured against the
    /// total at t = 0 (`start_energy`) and the static `equilibrium` (or why there is none):
    /// the start's, or with `at_end` the end's of a driven run (see
    /// [`EnergySummary::equilibrium`]).
    pub fn record_energy(
        &mut self,
        history: &EnergyHistory,
        start_energy: f64,
        equilibrium: Option<Result<Equilibrium, String>>,
        at_end: bool,
    ) {
        let EnergyHistory {
            first,
            last,
            max_drift,
            max_work,
            ..
        } = *history;
        // What the actuators, the loads and the moving supports put in, less what broke
        // away (not lost by the method).
        let put_in = last.actuation + last.external + last.supports - last.fracture;
        // Raising an adaptive κ puts energy into the barrier too (it is counted in `lost`
        // below): it is available to be lost, so a run that comes to rest loses at most
        // 100 % of what was available (the drop lost 100.23 % without it).
        let available = match &equilibrium {
            // Above the end's equilibrium: what the network started with and was given.
            Some(Ok(eq)) if at_end => {
                Some(start_energy - eq.potential_energy + put_in + last.stiffening)
            }
            Some(Ok(eq)) => Some(start_energy - eq.potential_energy + last.stiffening),
            _ => None,
        }
        .filter(|a| *a > 0.0);
        // Actuators, loads and moving supports put energy in: the drift is then measured
        // against the largest work they had done at a frame where that is larger, so
        // that it stays at the method's own level (the work, not only what is left
        // above the equilibrium, is what the method integrates).
        let work = last.external.abs() + last.supports.abs();
        let scale = match max_work > 0.0 {
            true => Some(available.map_or(max_work, |a| a.max(max_work))),
            false => available,
        };
        let relative = |x: f64| scale.map(|a| x / a);
        self.energy_drift = relative(last.balance() - first.balance());
        // With obstacles the barrier's energy counts as potential energy.
        // So is what raising an adaptive κ put into the barrier.
        let lost =
            first.total() + first.contact - last.total() - last.contact + put_in + last.stiffening;
        self.energy_lost_fraction = match (at_end, work > 0.0) {
            (true, _) => available.map(|a| lost / a),
            // Measured against the start's equilibrium, "lost" means nothing once loads
            // or supports have done work.
            (false, true) => None,
            (false, false) => relative(lost),
        };
        self.energy = Some(EnergySummary {
            initial: first.total(),
            last: last.total(),
            dissipated: last.dissipated,
            external: history.columns.work.then_some(last.external),
            supports: history.columns.work.then_some(last.supports),
            actuation: history.columns.actuation.then_some(last.actuation),
            fracture: history.columns.fracture.then_some(last.fracture),
            contact: history.columns.contact.then_some(last.contact),
            friction: history.columns.contact.then_some(last.friction),
            stiffening: history.columns.stiffening.then_some(last.stiffening),
            equilibrium: match &equilibrium {
                Some(Ok(eq)) => Some(eq.potential_energy),
                _ => None,
            },
            available,
            reference_at_end: at_end,
            max_relative_drift: relative(max_drift),
            equilibrium_error: match equilibrium {
                Some(Err(reason)) => Some(reason),
                _ => None,
            },
        });
    }
}

/// Writes `summary` to `dir/summary.json` atomically: a temporary file, then a rename.
pub fn write_summary(dir: &Path, summary: &Summary) -> io::Result<PathBuf> {
    // Whole, even when a signal's watchdog ends the process ([`crate::interrupt`]).
    crate::interrupt::critical(|| write_summary_now(dir, summary))
}

fn write_summary_now(dir: &Path, summary: &Summary) -> io::Result<PathBuf> {
    let path = dir.join(SUMMARY_FILE);
    let temporary = dir.join(format!(".{SUMMARY_FILE}.tmp"));
    {
        let mut file = BufWriter::with_capacity(1 << 16, super::folder::create(&temporary)?);
        write_summary_text(&mut file, summary)?;
        file.flush()?;
        file.get_ref().sync_all()?;
    }
    super::folder::rename(&temporary, &path)?;
    Ok(path)
}

/// The text of `summary.json`: [`pretty_json`] of `summary` and a line break, byte for
/// byte. serde_json writes the summary without the final state's per-node rows (10⁶
/// numbers for 10⁵ nodes of 3D, each a dozen formatter calls), and the rows are written
/// here, streamed, into their place.
fn write_summary_text(out: &mut impl Write, summary: &Summary) -> io::Result<()> {
    // Where the rows go in the text written without them: `final`'s keys, indented by
    // two levels (the `final` object in the summary's).
    const EMPTY_ROWS: &[u8] = b"\n    \"positions\": [],\n    \"velocities\": []\n  }";
    const POSITIONS_KEY: usize = b"\n    \"positions\": ".len();
    const VELOCITIES_KEY: &[u8] = b",\n    \"velocities\": ";
    let rows = &summary.final_state;
    if rows.positions.is_empty() && rows.velocities.is_empty() {
        out.write_all(&pretty_json(summary, 1 << 13)?)?;
        return out.write_all(b"\n");
    }
    let text = pretty_json(&summary.without_rows(), 1 << 13)?;
    let mut places = text
        .windows(EMPTY_ROWS.len())
        .enumerate()
        .filter(|(_, window)| *window == EMPTY_ROWS);
    let (Some((place, _)), None) = (places.next(), places.next()) else {
        // Not the expected shape (never so): serde_json writes it all.
        out.write_all(&pretty_json(summary, 1 << 13)?)?;
        return out.write_all(b"\n");
    };
    out.write_all(&text[..place + POSITIONS_KEY])?;
    write_rows_json(out, &rows.positions)?;
    out.write_all(VELOCITIES_KEY)?;
    write_rows_json(out, &rows.velocities)?;
    // What follows the velocities' `[]`: the end of `final` and the rest.
    out.write_all(&text[place + EMPTY_ROWS.len() - b"\n  }".len()..])?;
    out.write_all(b"\n")
}

/// `rows` as serde_json's pretty printer writes a `Vec<Vec<f64>>` that is the value of a
/// key two levels deep: rows indented by six spaces, numbers by eight, a non-finite number
/// as `null`, the numbers in serde_json's (zmij's) shortest form.
fn write_rows_json(out: &mut impl Write, rows: &NodeRows) -> io::Result<()> {
    if rows.is_empty() {
        return out.write_all(b"[]");
    }
    let mut chunk: Vec<u8> = Vec::with_capacity(1 << 16);
    chunk.push(b'[');
    for (r, row) in rows.iter().enumerate() {
        chunk.extend_from_slice(if r == 0 { b"\n      [" } else { b",\n      [" });
        for (k, &value) in row.iter().enumerate() {
            chunk.extend_from_slice(if k == 0 {
                b"\n        "
            } else {
                b",\n        "
            });
            if value == 0.0 {
                // Zero, the commonest number of all, as zmij writes it.
                chunk.extend_from_slice(if value.is_sign_negative() {
                    b"-0.0"
                } else {
                    b"0.0"
                });
            } else if value.is_finite() {
                chunk.extend_from_slice(zmij::Buffer::new().format_finite(value).as_bytes());
            } else {
                chunk.extend_from_slice(b"null");
            }
        }
        chunk.extend_from_slice(b"\n      ]");
        if chunk.len() > (1 << 16) - 256 {
            out.write_all(&chunk)?;
            chunk.clear();
        }
    }
    chunk.extend_from_slice(b"\n    ]");
    out.write_all(&chunk)
}

/// `value` as [`serde_json::to_vec_pretty`] writes it, byte for byte, but formatted in
/// memory with each line break and its indentation written at once: the summary of 10⁵
/// nodes has 10⁶ lines, and serde_json's formatter writes an indentation step at a time.
/// `capacity` is the expected length (a guess: the buffer grows as needed).
pub fn pretty_json<T: Serialize + ?Sized>(
    value: &T,
    capacity: usize,
) -> serde_json::Result<Vec<u8>> {
    let mut text = Vec::with_capacity(capacity);
    value.serialize(&mut serde_json::Serializer::with_formatter(
        &mut text,
        Pretty::default(),
    ))?;
    Ok(text)
}

/// serde_json's `PrettyFormatter` with its default two-space indentation: the same
/// calls write the same bytes.
#[derive(Default)]
struct Pretty {
    depth: usize,
    has_value: bool,
    /// `",\n"` and then at least `2 · depth` spaces.
    breaks: Vec<u8>,
}

impl Pretty {
    /// A line break (after a comma, with `comma`) and the indentation of `depth`.
    fn new_line<W: ?Sized + Write>(&mut self, writer: &mut W, comma: bool) -> io::Result<()> {
        let end = 2 + 2 * self.depth;
        if self.breaks.len() < end {
            self.breaks.clear();
            self.breaks.extend_from_slice(b",\n");
            self.breaks.resize(end + 16, b' ');
        }
        writer.write_all(&self.breaks[usize::from(!comma)..end])
    }
}

impl serde_json::ser::Formatter for Pretty {
    fn begin_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        writer.write_all(b"[")
    }
    fn end_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.depth -= 1;
        if self.has_value {
            self.new_line(writer, false)?;
        }
        writer.write_all(b"]")
    }
    fn begin_array_value<W: ?Sized + Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        self.new_line(writer, !first)
    }
    fn end_array_value<W: ?Sized + Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }
    fn begin_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        writer.write_all(b"{")
    }
    fn end_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.depth -= 1;
        if self.has_value {
            self.new_line(writer, false)?;
        }
        writer.write_all(b"}")
    }
    fn begin_object_key<W: ?Sized + Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        self.new_line(writer, !first)
    }
    fn begin_object_value<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        writer.write_all(b": ")
    }
    fn end_object_value<W: ?Sized + Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{pretty_json, NodeRows};

    /// The header is the names written one by one: every dimension, prefix, and node
    /// numbers of every length, in order or chosen.
    #[test]
    fn header_is_the_names_one_by_one() {
        let chosen = [
            0,
            7,
            9,
            10,
            99,
            100,
            101,
            12_345,
            999_999,
            1_000_000,
            1_000_001,
            usize::MAX - 1,
            usize::MAX,
            3,
            4,
            5,
        ];
        for dim in [1, 2, 3] {
            for prefix in ["", "v", "12345678", "123456789"] {
                let all: Vec<usize> = (0..1_200).chain(99_990..100_010).collect();
                for nodes in [&all[..], &chosen[..], &[][..]] {
                    assert_eq!(
                        super::header_for(dim, nodes, prefix),
                        super::header_piece_by_piece(dim, nodes, prefix)
                    );
                }
            }
        }
    }

    /// The fast formatter writes serde_json's pretty text byte for byte: nested and
    /// empty arrays and objects, deep nesting, strings, numbers, null.
    #[test]
    fn pretty_json_is_serde_jsons_pretty_text() {
        let mut deep = serde_json::json!([1.5]);
        for depth in 0..40 {
            deep = serde_json::json!({ "level": depth, "inner": [deep, [], {}], "e": {} });
        }
        let values = [
            serde_json::json!({
                "status": "completed", "error": null, "dt": 0.001, "n": 3,
                "final": { "t": 1.0, "positions": [[0.0, -0.0], [1e-7, 2.5e300]] },
                "empty": [], "none": {}, "warnings": ["a \"quoted\" one", "two"],
                "nested": [[[]], [{}], [[1, [2, [3]]]]],
            }),
            serde_json::json!([]),
            serde_json::json!({}),
            serde_json::json!(12.5),
            deep,
        ];
        for value in &values {
            assert_eq!(
                String::from_utf8(pretty_json(value, 16).unwrap()).unwrap(),
                serde_json::to_string_pretty(value).unwrap()
            );
        }
    }

    /// `summary.json` with its final rows written beside serde_json is serde_json's
    /// text of the whole summary, byte for byte: 2D and 3D rows, numbers of every kind
    /// (non-finite ones are `null`), empty rows, an equilibrium's rows (which serde_json
    /// writes), warnings that quote the text the rows' place is found by.
    #[test]
    fn summary_text_is_serde_jsons() {
        use super::{write_summary_text, EquilibriumSummary, Summary};
        let base: Summary = serde_json::from_value(serde_json::json!({
            "status": "completed", "name": "sheet", "method": "symplectic-euler",
            "dt": 0.001, "dim": 2, "nodes": 3,
            "warnings": ["a \"positions\": [],\n    \"velocities\": []\n  } in a warning"],
        }))
        .unwrap();
        let numbers = [
            0.0,
            -0.0,
            0.1,
            1e-5,
            -2.5e-5,
            1e15,
            1.5e16,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -9.810000000000001e-6,
            1e300,
            5e-324,
            1866680.7133789063,
            0.30000000000000004,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut random = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|k| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    if k % 3 == 0 {
                        numbers[(state % numbers.len() as u64) as usize]
                    } else {
                        f64::from_bits(state)
                    }
                })
                .collect()
        };
        let mut cases = Vec::new();
        for dim in [2, 3] {
            for nodes in [0, 1, 2, 7, 3_000] {
                let mut summary = base.clone();
                summary.dim = dim;
                summary.nodes = nodes;
                summary.final_state.t = 0.25;
                summary.final_state.positions = NodeRows::from_flat(&random(nodes * dim), dim);
                summary.final_state.velocities = NodeRows::from_flat(&random(nodes * dim), dim);
                cases.push(summary.clone());
                summary.final_state.velocities = NodeRows::default();
                cases.push(summary.clone());
                summary.equilibrium = Some(EquilibriumSummary {
                    residual_norm: 1e-9,
                    iterations: 3,
                    potential_energy: -2.0,
                    positions: NodeRows::from_flat(&random(2 * dim), dim),
                });
                summary.final_state.velocities = NodeRows::from_flat(&random(nodes * dim), dim);
                cases.push(summary);
            }
        }
        for summary in &cases {
            let mut text = Vec::new();
            write_summary_text(&mut text, summary).unwrap();
            let mut expected = pretty_json(summary, 16).unwrap();
            expected.push(b'\n');
            assert_eq!(
                String::from_utf8(text).unwrap(),
                String::from_utf8(expected).unwrap()
            );
        }
    }

    /// Per-node rows write as a `Vec<Vec<f64>>` does, read back to the same rows, and
    /// refuse rows of different lengths.
    #[test]
    fn node_rows_are_written_and_read_as_nested_lists() {
        let flat = [0.0, -0.0, 0.1, 1e300, -2.5, 7.0];
        for dim in [1, 2, 3] {
            let rows = NodeRows::from_flat(&flat, dim);
            let nested: Vec<Vec<f64>> = flat.chunks(dim).map(<[f64]>::to_vec).collect();
            assert_eq!(rows.len(), nested.len());
            assert_eq!(&rows[1], &nested[1][..]);
            let text = serde_json::to_string_pretty(&rows).unwrap();
            assert_eq!(text, serde_json::to_string_pretty(&nested).unwrap());
            let back: NodeRows = serde_json::from_str(&text).unwrap();
            assert_eq!(back, rows);
            assert_eq!(back.flat(), &flat[..]);
            assert!(back
                .flat()
                .iter()
                .zip(flat)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        let empty: NodeRows = serde_json::from_str("[]").unwrap();
        assert!(empty.is_empty() && empty == NodeRows::from_flat(&[], 2));
        assert_eq!(serde_json::to_string(&empty).unwrap(), "[]");
        let ragged = serde_json::from_str::<NodeRows>("[[1, 2], [3]]").unwrap_err();
        assert!(
            ragged
                .to_string()
                .contains("node 1 has 1 numbers, node 0 has 2"),
            "{ragged}"
        );
        assert!(serde_json::from_str::<NodeRows>("[[], []]").is_err());
        assert!(serde_json::from_str::<NodeRows>("[1, 2]").is_err());
    }
}

//! Readers for the nodes, springs and masses files.
//!
//! One record per line; fields separated by commas, whitespace or both; `#` starts a
//! comment; blank lines, a UTF-8 byte-order mark and Windows line endings are accepted;
//! a trailing comma is allowed. Every other irregularity is an error that names the
//! file, the line and the column: nothing is skipped.
//! The readers stream: memory grows with the records kept, not with the file. A line
//! is at most [`MAX_LINE_BYTES`] long and a field at most [`MAX_FIELD_BYTES`]; a file
//! with more records than the machine's memory could run stops at the line where it
//! outgrows it ([`crate::limits`]). Messages quote at most
//! [`QUOTE_CHARS`] characters of a field.

use super::InputError;
use crate::limits::{
    human_bytes, quote, RecordBudget, MAX_FIELD_BYTES, MAX_LINE_BYTES, QUOTE_CHARS,
};
use std::io::BufRead;
use std::path::Path;

/// A field-level problem in one line, before the file and line are attached.
#[derive(Debug)]
pub(crate) struct FieldError {
    /// 0-based field index, if the problem is in one field.
    field: Option<usize>,
    message: String,
}

impl FieldError {
    fn at(field: usize, message: impl Into<String>) -> Self {
        Self {
            field: Some(field),
            message: message.into(),
        }
    }
    fn line(message: impl Into<String>) -> Self {
        Self {
            field: None,
            message: message.into(),
        }
    }
}

/// The fields of one data line.
pub(crate) struct Record<'a> {
    text: &'a str,
    spans: &'a [Span],
}

impl Record<'_> {
    fn len(&self) -> usize {
        self.spans.len()
    }
    #[inline]
    fn field(&self, k: usize) -> &str {
        let Span { start, end, .. } = self.spans[k];
        &self.text[start..end]
    }
    /// Field `k` as a finite number; `what` names it in the error.
    #[inline]
    fn number(&self, k: usize, what: &str) -> Result<f64, FieldError> {
        self.number_as(k, what, "a decimal such as 1.5 or -2e-3")
    }

    /// [`number`](Self::number), saying what was `expected` where the field is no number.
    #[inline]
    fn number_as(&self, k: usize, what: &str, expected: &str) -> Result<f64, FieldError> {
        match self.spans[k].short_decimal() {
            Some(value) => Ok(value),
            None => self.parsed_number(k, what, expected),
        }
    }

    /// [`number_as`](Self::number_as) for a field that is no short decimal: out of line,
    /// so that the short ones' path stays a few instructions.
    #[cold]
    #[inline(never)]
    fn parsed_number(&self, k: usize, what: &str, expected: &str) -> Result<f64, FieldError> {
        let field = self.field(k);
        let parsed = field.parse::<f64>();
        if let Ok(v) = parsed.as_ref().copied() {
            if v.is_finite() {
                return Ok(v);
            }
        }
        let text = quote(field);
        match parsed {
            Ok(v) if v.is_finite() => Ok(v),
            // `nan`, `inf`, `infinity` have no digits; `1e400` overflowed.
            Ok(_) if !field.bytes().any(|b| b.is_ascii_digit()) => Err(FieldError::at(
                k,
                format!("{what} is `{text}`; it must be a finite number"),
            )),
            Ok(_) => Err(FieldError::at(
                k,
                format!("{what} `{text}` is too large for a 64-bit float (limit about 1.8e308)"),
            )),
            Err(_) => Err(FieldError::at(
                k,
                format!("{what} `{text}` is not a number; expected {expected}"),
            )),
        }
    }
    /// Field `k` as a node index: a whole, non-negative number (`3` or `3.0`).
    #[inline]
    fn index(&self, k: usize, what: &str) -> Result<usize, FieldError> {
        match self.spans[k].digits_only() {
            Some(index) => Ok(index),
            None => self.parsed_index(k, what),
        }
    }

    /// [`index`](Self::index) for a field that is not plain digits, out of line.
    #[cold]
    #[inline(never)]
    fn parsed_index(&self, k: usize, what: &str) -> Result<usize, FieldError> {
        if let Ok(i) = self.field(k).parse::<usize>() {
            return Ok(i);
        }
        let text = quote(self.field(k));
        let value = self.number_as(k, what, "a node index, a whole number ≥ 0 such as 0 or 12")?;
        if value < 0.0 {
            Err(FieldError::at(
                k,
                format!("{what} `{text}` is negative; node indices start at 0"),
            ))
        } else if value.fract() != 0.0 {
            Err(FieldError::at(
                k,
                format!("{what} `{text}` is not a whole number; node indices are 0, 1, 2, …"),
            ))
        } else if value > u32::MAX as f64 {
            Err(FieldError::at(
                k,
                format!("{what} `{text}` is too large for a node index"),
            ))
        } else {
            Ok(value as usize)
        }
    }
}

/// One field of a line: where it lies, and its digits read while [`split_fields`] found
/// its end, so that the numbers of a 10⁶-line file are not scanned twice.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    start: usize,
    end: usize,
    /// The digits as one integer, where the field is a short plain decimal (an optional
    /// `-`, at most 19 digits with at most one `.`, their integer `≤ 2⁵³`).
    whole: u64,
    /// The digits after the point (0 without one), or [`NOT_SHORT`].
    scale: u8,
    /// Whether the field starts with `-`.
    negative: bool,
    /// Whether it has a `.`.
    point: bool,
}

impl Span {
    /// A placeholder, before a field is scanned.
    const NONE: Self = Self {
        start: 0,
        end: 0,
        whole: 0,
        scale: NOT_SHORT,
        negative: false,
        point: false,
    };
}

/// [`Span::scale`] of a field that is no short decimal.
const NOT_SHORT: u8 = u8::MAX;

/// `10^e` for the digit runs that [`digit_run`] reads.
const POWERS_OF_TEN_U64: [u64; 8] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The eight bytes `bytes[pos..pos + 8]` as a little-endian word, with zeros for those
/// past the end of `bytes` (a zero byte is no digit, so a run of digits stops there).
#[inline(always)]
fn eight_bytes(bytes: &[u8], pos: usize) -> u64 {
    if let Some(word) = bytes.get(pos..pos + 8) {
        u64::from_le_bytes(word.try_into().expect("8 bytes"))
    } else if pos >= bytes.len() {
        0
    } else if bytes.len() >= 8 {
        // The last eight bytes, shifted so that `bytes[pos]` comes first: 1 to 7 of them.
        let last = bytes.len() - 8;
        let word = u64::from_le_bytes(bytes[last..].try_into().expect("8 bytes"));
        word >> (8 * (pos - last))
    } else {
        bytes[pos..]
            .iter()
            .rev()
            .fold(0, |word, &b| word << 8 | u64::from(b))
    }
}

/// The value and length of the run of 1 to 7 ASCII digits at `bytes[pos..]`; `None`
/// where there is no digit there, or 8 or more. The bytes are tested and the digits
/// combined eight at a time (the pairs, then the fours, then the eight, by
/// multiplications).
#[inline(always)]
fn digit_run(bytes: &[u8], pos: usize) -> Option<(u64, usize)> {
    const HIGH: u64 = 0x8080_8080_8080_8080;
    const ZEROS: u64 = 0x3030_3030_3030_3030;
    // `b'0'..=b'9'` become 0 to 9, and the first byte that is no digit a byte with its
    // high bit set, or one that adding 0x76 gives it: one below `b'0'` wraps to 0xd0 or
    // more, one above `b'9'` is 10 or more. A digit neither borrows nor carries, so the
    // bytes before the first other one are exact; what comes after it is not used.
    let values = eight_bytes(bytes, pos).wrapping_sub(ZEROS);
    let not_digits = (values | values.wrapping_add(0x7676_7676_7676_7676)) & HIGH;
    let count = not_digits.trailing_zeros() as usize / 8;
    if count.wrapping_sub(1) >= 7 {
        return None; // no digit, or eight
    }
    // The run's digits in the top bytes, zeros before them: the first digit is the most
    // significant of eight.
    let mut word = values << (8 * (8 - count));
    word = word.wrapping_mul(10).wrapping_add(word >> 8); // pairs
    let pairs = 0x0000_00ff_0000_00ff;
    word = ((word & pairs).wrapping_mul(100 + (1_000_000 << 32)))
        .wrapping_add(((word >> 16) & pairs).wrapping_mul(1 + (10_000 << 32)))
        >> 32;
    Some((word, count))
}

/// `10^e` for the scales that [`Span::short_decimal`] reads: all exact doubles.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

impl Span {
    /// The field `bytes[start..]` up to its first separator, `#` or the end, with its digits
    /// read; `bytes[start]` is part of a field. A field of an optional `-`, at most 7
    /// digits, and optionally a `.` and at most 7 more (the `i j k` of a springs file) is
    /// read eight bytes at a time ([`Span::scan_eight`]); any other by [`Span::scan_bytes`].
    #[inline]
    fn scan(bytes: &[u8], start: usize) -> Self {
        match Self::scan_eight(bytes, start) {
            Some(span) => span,
            None => Self::scan_bytes(bytes, start),
        }
    }

    /// [`scan`](Self::scan) of a field `-ddd.ddd` (the `-` and the point optional, 1 to 7
    /// digits before the point, 1 to 7 after one) that ends at a separator, `#` or the
    /// end: its digit runs found and read eight bytes at a time, about a quarter of the
    /// instructions of a loop over the bytes. `None` for any other field, which
    /// [`scan_bytes`](Self::scan_bytes) reads; where this answers, that gives the same.
    #[inline(always)]
    fn scan_eight(bytes: &[u8], start: usize) -> Option<Self> {
        let negative = bytes[start] == b'-';
        let mut pos = start + usize::from(negative);
        let (mut whole, count) = digit_run(bytes, pos)?;
        pos += count;
        let point = bytes.get(pos) == Some(&b'.');
        let mut scale = 0;
        if point {
            let (fraction, digits) = digit_run(bytes, pos + 1)?;
            whole = whole * POWERS_OF_TEN_U64[digits] + fraction;
            scale = digits;
            pos += 1 + digits;
        }
        // Anything but a separator, `#` or the end after the digits: another kind of field.
        if bytes
            .get(pos)
            .is_some_and(|&c| BYTE_CLASSES[usize::from(c)] == ByteClass::Field)
        {
            return None;
        }
        // At most 14 digits: below 2⁵³, a short decimal.
        Some(Self {
            start,
            end: pos,
            whole,
            scale: scale as u8,
            negative,
            point,
        })
    }

    /// [`scan`](Self::scan) byte by byte, for any field.
    #[inline]
    fn scan_bytes(bytes: &[u8], start: usize) -> Self {
        let negative = bytes[start] == b'-';
        let mut pos = start + usize::from(negative);
        // The digits in `whole`, wrapping past 19 of them (which are refused below).
        let mut whole = 0_u64;
        let mut digits = |pos: &mut usize| {
            while let Some(digit) = bytes.get(*pos).map(|c| c.wrapping_sub(b'0')) {
                if digit >= 10 {
                    break;
                }
                whole = whole.wrapping_mul(10).wrapping_add(u64::from(digit));
                *pos += 1;
            }
        };
        digits(&mut pos);
        let point = bytes.get(pos) == Some(&b'.');
        let mut scale = 0;
        if point {
            pos += 1;
            let after = pos;
            digits(&mut pos);
            scale = pos - after;
        }
        let ends = |pos: usize| {
            bytes
                .get(pos)
                .is_none_or(|&c| BYTE_CLASSES[usize::from(c)] != ByteClass::Field)
        };
        let count = pos - start - usize::from(negative) - usize::from(point);
        // A 20th digit may have overflowed `u64`; `parse` reads such a field.
        let short = ends(pos)
            && count > 0
            && count <= 19
            && whole <= 1 << 53
            && scale < POWERS_OF_TEN.len();
        while !ends(pos) {
            pos += 1;
        }
        Self {
            start,
            end: pos,
            whole,
            scale: if short { scale as u8 } else { NOT_SHORT },
            negative,
            point,
        }
    }

    /// The value of a short plain decimal (`-12.375`, `100`, `0.5`): its digits' integer
    /// `w ≤ 2⁵³` and `10^e` (`e ≤ 22` digits after the point) are exact doubles, so one
    /// division gives the correctly rounded value, the same bits as `str::parse::<f64>`
    /// (Clinger's fast path). `None` for anything else, which `parse` then reads.
    #[inline]
    fn short_decimal(&self) -> Option<f64> {
        let power = *POWERS_OF_TEN.get(usize::from(self.scale))?;
        let magnitude = self.whole as f64 / power;
        Some(if self.negative { -magnitude } else { magnitude })
    }

    /// The value of a field of digits only (`0`, `12`, `007`, below `2⁵³`), as
    /// `str::parse::<usize>` reads it; `None` for anything else, which that then reads.
    #[inline]
    fn digits_only(&self) -> Option<usize> {
        let plain = self.scale != NOT_SHORT && !self.negative && !self.point;
        plain.then_some(self.whole as usize)
    }
}

/// What a byte is to [`split_fields`].
#[derive(Clone, Copy, PartialEq, Eq)]
enum ByteClass {
    /// Part of a field (any byte of a multi-byte character is).
    Field,
    /// ASCII whitespace: ends a field.
    Space,
    /// `,`: ends a field; two in a row leave an empty one.
    Comma,
    /// `#`: the rest of the line is a comment.
    Comment,
}

/// [`ByteClass`] of every byte, looked up once per byte of a 10⁶-line file.
const BYTE_CLASSES: [ByteClass; 256] = {
    let mut classes = [ByteClass::Field; 256];
    let mut b = 0;
    while b < 256 {
        classes[b] = match b as u8 {
            b',' => ByteClass::Comma,
            b'#' => ByteClass::Comment,
            c if c.is_ascii_whitespace() => ByteClass::Space,
            _ => ByteClass::Field,
        };
        b += 1;
    }
    classes
};

/// Splits `text` into field spans up to a `#`, and returns the length of what is before
/// it (the data; all of `text` without one). Separators are commas and whitespace (a
/// line's `\r` too); an empty field (two commas in a row, or a leading comma) is an
/// error, a trailing comma is not.
fn split_fields(text: &str, spans: &mut Vec<Span>) -> Result<usize, FieldError> {
    spans.clear();
    let bytes = text.as_bytes();
    let mut pos = 0;
    let mut after_comma = true; // at the start a comma would open an empty field
    while pos < bytes.len() {
        match BYTE_CLASSES[usize::from(bytes[pos])] {
            ByteClass::Space => pos += 1,
            ByteClass::Comma => {
                if after_comma {
                    return Err(FieldError::line(format!(
                        "empty field at column {}: separate fields by one comma and/or spaces",
                        text[..pos].chars().count() + 1
                    )));
                }
                after_comma = true;
                pos += 1;
            }
            ByteClass::Comment => return Ok(pos),
            ByteClass::Field => {
                let span = Span::scan(bytes, pos);
                let start = pos;
                pos = span.end;
                if pos - start > MAX_FIELD_BYTES {
                    return Err(FieldError::line(format!(
                        "the field at column {} is {} bytes long (`{}`); a number needs at \
                         most a few dozen characters, and a field may have {MAX_FIELD_BYTES}",
                        text[..start].chars().count() + 1,
                        pos - start,
                        quote(&text[start..pos])
                    )));
                }
                spans.push(span);
                after_comma = false;
            }
        }
    }
    Ok(bytes.len())
}

/// The fields of the plain line `bytes[..length]` (`bytes[length]` is its `\n`, and the
/// reader's buffer goes on after it): 1 to 4 fields that [`Span::scan_eight`] reads
/// (`-ddd.ddd`), each after one space (the first at the start), and perhaps a `\r` at
/// the end; `None` for any other line, or where the buffer ends within eight bytes of
/// the line's end. They are the spans that [`split_fields`] finds in the line: a run of
/// digits stops at its end (`\r` or `\n`) as it stops at the end of the line's text.
#[inline]
fn plain_fields(bytes: &[u8], length: usize, spans: &mut [Span; 4]) -> Option<usize> {
    if bytes.len() < length + 8 {
        return None; // eight bytes may not be there to read from every field's start
    }
    let length = match length.checked_sub(1) {
        Some(last) if bytes[last] == b'\r' => last,
        _ => length,
    };
    let mut pos = 0;
    for (n, slot) in spans.iter_mut().enumerate() {
        if pos >= length {
            return None; // an empty line, or a space at its end
        }
        *slot = Span::scan_eight(bytes, pos)?;
        pos = slot.end;
        if pos == length {
            return Some(n + 1);
        }
        if bytes[pos] != b' ' {
            return None;
        }
        pos += 1;
    }
    None
}

/// Records between two checks of the memory budget.
const BUDGET_INTERVAL: usize = 1 << 12;

/// Reads every data line of `reader` and hands it to `record` with its 1-based line
/// number. `path` names the file in errors; `what` the records ("nodes", "springs",
/// "masses") in the memory budget's.
///
/// Lines are taken from the reader's buffer where they lie whole in it, and copied only
/// where one straddles two fills (or is the last, unended one).
pub(crate) fn read_records<R: BufRead>(
    reader: R,
    path: &Path,
    what: &'static str,
    record: impl FnMut(usize, &Record<'_>) -> Result<(), FieldError>,
) -> Result<usize, InputError> {
    read_hashed_records(reader, path, what, |_| {}, record)
}

/// [`read_records`], handing every byte of the file, in order, to `hash`: a line's bytes
/// and its `\n` just before the line is read, so that a hash that waits on each byte
/// (FNV-1a waits on a multiplication) runs beside the reading instead of after it.
pub(crate) fn read_hashed_records<R: BufRead>(
    reader: R,
    path: &Path,
    what: &'static str,
    hash: impl FnMut(&[u8]),
    mut record: impl FnMut(usize, &Record<'_>) -> Result<(), FieldError>,
) -> Result<usize, InputError> {
    let no_plain_lines = |_: &mut (), _: usize, _: &[u8], _: usize| false;
    read_plain_or_records(
        reader,
        path,
        what,
        hash,
        &mut (),
        no_plain_lines,
        |(), line, r| record(line, r),
    )
}

/// [`read_hashed_records`], offering each line that lies whole in the reader's buffer
/// to `plain` first, as the buffer from the line's start and the line's length (its `\n`
/// follows): a reader's fast path for the lines it writes
/// itself, which takes the line (and returns `true`) only where it reads it exactly as
/// `record` would, and otherwise leaves `state` as it was. Every other line is taken
/// apart into fields for `record`. Both work on `state`.
pub(crate) fn read_plain_or_records<R: BufRead, S>(
    mut reader: R,
    path: &Path,
    what: &'static str,
    mut hash: impl FnMut(&[u8]),
    state: &mut S,
    mut plain: impl FnMut(&mut S, usize, &[u8], usize) -> bool,
    mut record: impl FnMut(&mut S, usize, &Record<'_>) -> Result<(), FieldError>,
) -> Result<usize, InputError> {
    // The start of a line that the buffer cut off, waiting for its end.
    let mut carried: Vec<u8> = Vec::new();
    let mut spans = Vec::new();
    let mut line = 0;
    let mut records = 0;
    let budget = RecordBudget::new(what);
    // One line without its `\n` (and, where known valid, as text): whether it held a
    // record.
    let mut data_line = |state: &mut S,
                         line: usize,
                         bytes: &[u8],
                         checked: Option<&str>|
     -> Result<bool, InputError> {
        let content = bytes.strip_suffix(b"\r").unwrap_or(bytes);
        if content.len() > MAX_LINE_BYTES {
            return Err(too_long(path, line, content));
        }
        let located = |field: Option<usize>, column: Option<usize>, message: String| {
            InputError::at(path, line, column.or(field), message)
        };
        let mut text = match checked {
            Some(text) => text,
            None => std::str::from_utf8(bytes).map_err(|e| {
                located(
                    None,
                    Some(e.valid_up_to() + 1),
                    "the line is not valid UTF-8 text; save the file as plain text (UTF-8)".into(),
                )
            })?,
        };
        if line == 1 {
            text = text.strip_prefix('\u{feff}').unwrap_or(text);
        }
        let text = text.trim_end_matches(['\n', '\r']);
        let data_length =
            split_fields(text, &mut spans).map_err(|e| located(None, None, e.message))?;
        let data = &text[..data_length];
        if spans.is_empty() {
            return Ok(false);
        }
        let fields = Record {
            text: data,
            spans: &spans,
        };
        record(state, line, &fields).map_err(|e| {
            let column = e.field.map(|k| data[..spans[k].start].chars().count() + 1);
            let mut message = e.message;
            if data.contains(';') {
                // Newcomer trial 27: `1; 0` was called a line of text.
                message.push_str(
                    "; `;` does not separate the numbers of a line: separate them by spaces, \
                     tabs or commas",
                );
            } else if looks_like_stray_text(data) {
                message.push_str(
                    "; this line looks like text, not data (a notebook `%%writefile` line or a \
                     header?): delete it or comment it out with `#`",
                );
            }
            located(None, column, message)
        })?;
        Ok(true)
    };
    // Counts a record, and checks the memory budget (and for a stop) every so often.
    let counted = |line: usize, records: &mut usize| -> Result<(), InputError> {
        *records += 1;
        if *records % BUDGET_INTERVAL == 0 {
            crate::interrupt::check().map_err(|stop| interrupted(path, stop))?;
            budget
                .check(*records)
                .map_err(|message| InputError::at(path, line, None, message))?;
        }
        Ok(())
    };
    loop {
        crate::interrupt::check().map_err(|stop| interrupted(path, stop))?;
        let buffer = reader
            .fill_buf()
            .map_err(|source| InputError::io(path, source))?;
        if buffer.is_empty() {
            if !carried.is_empty() && data_line(state, line + 1, &carried, None)? {
                counted(line + 1, &mut records)?;
            }
            return Ok(records);
        }
        // The whole fill checked as UTF-8 at once (a character cut at its end: line by
        // line instead), far cheaper than a check per short line.
        let checked = std::str::from_utf8(buffer).ok();
        let mut used = 0;
        while let Some(end) = newline(&buffer[used..]) {
            let rest = &buffer[used..];
            let piece = &rest[..end];
            hash(&rest[..=end]);
            let start = used;
            used += end + 1;
            line += 1;
            let held = if carried.is_empty() {
                plain(state, line, rest, end) || {
                    let text = checked.map(|text| &text[start..start + end]);
                    data_line(state, line, piece, text)?
                }
            } else {
                carried.extend_from_slice(piece);
                let held = data_line(state, line, &carried, None)?;
                carried.clear();
                held
            };
            if held {
                counted(line, &mut records)?;
            }
        }
        hash(&buffer[used..]);
        carried.extend_from_slice(&buffer[used..]);
        let filled = buffer.len();
        reader.consume(filled);
        // Longer than a line may be even if a `\r\n` comes next: no need to read on.
        if carried.len() > MAX_LINE_BYTES + 1 {
            return Err(too_long(path, line + 1, &carried));
        }
    }
}

/// The index of the first `\n` in `bytes`, eight bytes at a time: a third of the
/// instructions of a byte-by-byte search, which a 10⁶-line file spends per byte.
#[inline]
fn newline(bytes: &[u8]) -> Option<usize> {
    const ONES: u64 = u64::from_ne_bytes([1; 8]);
    const NEWLINES: u64 = u64::from_ne_bytes([b'\n'; 8]);
    let mut words = bytes.chunks_exact(8);
    let mut offset = 0;
    for word in &mut words {
        let word = u64::from_le_bytes(word.try_into().expect("8 bytes")) ^ NEWLINES;
        // A high bit in each zero byte of `word` (a `\n`), and perhaps in bytes after
        // the first one, which a borrow reached: the lowest set bit is the first `\n`.
        let zeros = word.wrapping_sub(ONES) & !word & (ONES << 7);
        if zeros != 0 {
            return Some(offset + zeros.trailing_zeros() as usize / 8);
        }
        offset += 8;
    }
    let rest = words.remainder().iter().position(|&b| b == b'\n');
    rest.map(|k| offset + k)
}

/// The error of a line longer than [`MAX_LINE_BYTES`] (`content`: at least its start).
fn too_long(path: &Path, line: usize, content: &[u8]) -> InputError {
    InputError::at(
        path,
        line,
        None,
        format!(
            "the line is longer than {} (`{}…`): a record is one short line; is this the \
             right file?",
            human_bytes(MAX_LINE_BYTES as u64),
            String::from_utf8_lossy(&content[..QUOTE_CHARS])
                .trim_end_matches('\u{fffd}')
                .escape_debug()
        ),
    )
}

/// A read stopped by SIGINT or SIGTERM, as an error of `path`.
fn interrupted(path: &Path, stop: crate::interrupt::Interrupted) -> InputError {
    InputError::io(
        path,
        std::io::Error::new(std::io::ErrorKind::Interrupted, stop),
    )
}

/// `"1 field"`, `"3 fields"`.
fn fields(n: usize) -> String {
    if n == 1 {
        "1 field".into()
    } else {
        format!("{n} fields")
    }
}

/// A line whose first field is not a number, not even NaN or infinity.
fn looks_like_stray_text(data: &str) -> bool {
    // Not when the first field reads as a number at all (`nan`, `inf` and `1e400` do),
    // nor when it starts as one (`1.0.0` is a mistyped number, not a header).
    data.split([',', ' ', '\t'])
        .find(|field| !field.is_empty())
        .is_some_and(|first| {
            first.parse::<f64>().is_err()
                && !first.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c))
        })
}

/// Node positions read from a nodes file.
#[derive(Clone, Debug, PartialEq)]
pub struct NodesFile {
    /// 2 or 3, from the column count.
    pub dim: usize,
    /// Flat positions, m.
    pub positions: Vec<f64>,
    /// The line of each node.
    pub lines: Vec<usize>,
}

/// Reads a nodes file: `x, y` or `x, y, z` per line, the same on every line.
pub fn read_nodes<R: BufRead>(reader: R, path: &Path) -> Result<NodesFile, InputError> {
    read_vectors(reader, path, &NODE_ROWS, |_| {})
}

/// [`read_nodes`], handing the file's bytes to `hash` ([`read_hashed_records`]).
pub(crate) fn read_hashed_nodes<R: BufRead>(
    reader: R,
    path: &Path,
    hash: impl FnMut(&[u8]),
) -> Result<NodesFile, InputError> {
    read_vectors(reader, path, &NODE_ROWS, hash)
}

/// Reads a velocities file: `vx, vy` or `vx, vy, vz` (m/s) per line, one line per node,
/// in the nodes file's format. That the rows match the nodes is checked by
/// [`crate::io::load`].
pub fn read_velocities<R: BufRead>(reader: R, path: &Path) -> Result<NodesFile, InputError> {
    read_vectors(reader, path, &VELOCITY_ROWS, |_| {})
}

/// What the rows of a file of one 2D or 3D vector per node are called in its errors.
struct VectorRows {
    /// The records, as the memory budget names them.
    what: &'static str,
    /// One record, as the messages name it.
    one: &'static str,
    /// The components' names.
    axes: [&'static str; 3],
    /// The unit.
    unit: &'static str,
    /// What the components are called together.
    parts: &'static str,
}

const NODE_ROWS: VectorRows = VectorRows {
    what: "nodes",
    one: "node",
    axes: ["x", "y", "z"],
    unit: "m",
    parts: "coordinates",
};

const VELOCITY_ROWS: VectorRows = VectorRows {
    what: "velocities",
    one: "velocity",
    axes: ["vx", "vy", "vz"],
    unit: "m/s",
    parts: "components",
};

/// Reads one 2D or 3D vector per line, the same dimension on every line.
fn read_vectors<R: BufRead>(
    reader: R,
    path: &Path,
    rows: &VectorRows,
    hash: impl FnMut(&[u8]),
) -> Result<NodesFile, InputError> {
    let VectorRows {
        what,
        one,
        axes,
        unit,
        parts,
    } = rows;
    let [ax, ay, az] = axes;
    let mut nodes = NodesFile {
        dim: 0,
        positions: Vec::new(),
        lines: Vec::new(),
    };
    let mut first_line = 0;
    read_hashed_records(reader, path, what, hash, |line, record| {
        let n = record.len();
        if nodes.dim == 0 {
            if n != 2 && n != 3 {
                return Err(FieldError::line(format!(
                    "found {}; a {one} is `{ax} {ay}` (2D) or `{ax} {ay} {az}` (3D), in {unit}",
                    fields(n)
                )));
            }
            nodes.dim = n;
            first_line = line;
        } else if n != nodes.dim {
            return Err(FieldError::line(format!(
                "found {}, but line {first_line} has {}: every {one} needs the same \
                 number of {parts} ({} for this {}D network)",
                fields(n),
                nodes.dim,
                nodes.dim,
                nodes.dim
            )));
        }
        for (k, axis) in axes.iter().enumerate().take(n) {
            nodes.positions.push(record.number(k, axis)?);
        }
        nodes.lines.push(line);
        Ok(())
    })?;
    if nodes.lines.is_empty() {
        return Err(InputError::file(
            path,
            format!(
                "no {what}: the file is empty or holds only comments; expected one `{ax} {ay}` \
                 (2D) or `{ax} {ay} {az}` (3D) line per node"
            ),
        ));
    }
    Ok(nodes)
}

/// One line of a springs file.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SpringRecord {
    /// First node.
    pub i: usize,
    /// Second node.
    pub j: usize,
    /// Stiffness, N.
    pub stiffness: f64,
    /// Rest length `l` (m) from the 4th column; `None` in a 3-column file, where `l` is
    /// the initial length.
    pub rest_length: Option<f64>,
    /// The line.
    pub line: usize,
}

/// Reads a springs file: `i, j, k` per line with 0-based node indices, or `i, j, k, l`
/// with the rest length `l` (m), the same on every line. Whether the indices exist,
/// differ, `k > 0` and `l > 0` is checked when the network is built
/// ([`crate::network::Network::new`], [`crate::network::Network::with_rest_lengths`]),
/// and reported with this file's line.
pub fn read_springs<R: BufRead>(reader: R, path: &Path) -> Result<Vec<SpringRecord>, InputError> {
    let mut springs = Vec::new();
    // The column count of the first spring, and its line.
    let mut columns = (0, 0);
    read_records(reader, path, "springs", |line, record| {
        springs.push(spring_record(line, record, &mut columns)?);
        Ok(())
    })?;
    if springs.is_empty() {
        return Err(no_springs(path));
    }
    Ok(springs)
}

/// The springs of a springs file by columns, what the network is built from: `(i, j,
/// k)`, the rest lengths if the file gives them, and each spring's line.
#[derive(Debug, PartialEq)]
pub(crate) struct SpringColumns {
    pub(crate) triples: Vec<(usize, usize, f64)>,
    pub(crate) rest_lengths: Option<Vec<f64>>,
    pub(crate) lines: Vec<usize>,
}

/// [`read_springs`] by columns: the same springs, lines and errors, without a record of
/// 48 bytes a spring (10⁷ springs: 480 MB) to take apart afterwards.
pub(crate) fn read_spring_columns<R: BufRead>(
    reader: R,
    path: &Path,
    hash: impl FnMut(&[u8]),
) -> Result<SpringColumns, InputError> {
    let springs = SpringColumns {
        triples: Vec::new(),
        rest_lengths: None,
        lines: Vec::new(),
    };
    // The springs, the rest lengths read, and the first spring's column count and line.
    let mut state = (springs, Vec::new(), (0, 0));
    // A plain line, `i j k` or `i j k l` of plain digits and decimals between single
    // spaces (what `springnet generate` writes): its spring without the fields taken apart,
    // the same as `spring_record` reads from them.
    let plain = |(springs, rest_lengths, columns): &mut (SpringColumns, Vec<f64>, _),
                 line: usize,
                 bytes: &[u8],
                 length: usize| {
        let mut spans = [Span::NONE; 4];
        let Some(n) = plain_fields(bytes, length, &mut spans) else {
            return false;
        };
        let &mut (expected, _) = columns;
        let (Some(i), Some(j), Some(stiffness)) = (
            spans[0].digits_only(),
            spans[1].digits_only(),
            spans[2].short_decimal(),
        ) else {
            return false; // too few fields, or an index such as `3.0`
        };
        // 3 or 4 fields here: as many as the first spring's, if one was read.
        if expected != 0 && n != expected {
            return false;
        }
        if n == 4 {
            let Some(rest_length) = spans[3].short_decimal() else {
                return false;
            };
            rest_lengths.push(rest_length);
        }
        if expected == 0 {
            *columns = (n, line);
        }
        springs.triples.push((i, j, stiffness));
        springs.lines.push(line);
        true
    };
    read_plain_or_records(
        reader,
        path,
        "springs",
        hash,
        &mut state,
        plain,
        |(springs, rest_lengths, columns), line, record| {
            let spring = spring_record(line, record, columns)?;
            springs.triples.push((spring.i, spring.j, spring.stiffness));
            if let Some(rest_length) = spring.rest_length {
                rest_lengths.push(rest_length);
            }
            springs.lines.push(line);
            Ok(())
        },
    )?;
    let (mut springs, rest_lengths, columns) = state;
    if springs.lines.is_empty() {
        return Err(no_springs(path));
    }
    // One column count on every line: all rest lengths are given, or none.
    if columns.0 == 4 {
        springs.rest_lengths = Some(rest_lengths);
    }
    Ok(springs)
}

/// The error of a springs file without springs.
fn no_springs(path: &Path) -> InputError {
    InputError::file(
        path,
        "no springs: the file is empty or holds only comments; expected one `i j k` (or \
         `i j k l`) line per spring",
    )
}

/// The spring on `line`; `columns` holds the first spring's column count and line (0
/// before it), which every spring must have.
#[inline]
fn spring_record(
    line: usize,
    record: &Record<'_>,
    columns: &mut (usize, usize),
) -> Result<SpringRecord, FieldError> {
    let n = record.len();
    if columns.0 == 0 {
        if n != 3 && n != 4 {
            return Err(FieldError::line(format!(
                "found {}; a spring is `i j k` (two 0-based node indices and a \
                 stiffness in N) or `i j k l` (and its rest length in m)",
                fields(n)
            )));
        }
        *columns = (n, line);
    } else if n != columns.0 {
        return Err(FieldError::line(format!(
            "found {}, but line {} has {}: every spring needs the same columns, `i j k` \
             (rest length = initial length) or `i j k l` (rest length l in m) on every line",
            fields(n),
            columns.1,
            columns.0
        )));
    }
    let i = record.index(0, "node index i")?;
    let j = record.index(1, "node index j")?;
    let stiffness = record.number(2, "stiffness k")?;
    let rest_length = match n {
        4 => Some(record.number(3, "rest length l")?),
        _ => None,
    };
    Ok(SpringRecord {
        i,
        j,
        stiffness,
        rest_length,
        line,
    })
}

/// Reads a masses file: one mass in kg per line. Returns `(mass, line)`; that each is
/// `> 0` is checked when the network is built.
pub fn read_masses<R: BufRead>(reader: R, path: &Path) -> Result<Vec<(f64, usize)>, InputError> {
    read_hashed_masses(reader, path, |_| {})
}

/// [`read_masses`], handing the file's bytes to `hash` ([`read_hashed_records`]).
pub(crate) fn read_hashed_masses<R: BufRead>(
    reader: R,
    path: &Path,
    hash: impl FnMut(&[u8]),
) -> Result<Vec<(f64, usize)>, InputError> {
    let mut masses = Vec::new();
    read_hashed_records(reader, path, "masses", hash, |line, record| {
        if record.len() != 1 {
            return Err(FieldError::line(format!(
                "found {}; expected one mass (kg) per line, in node order",
                fields(record.len())
            )));
        }
        let mass = record.number(0, "mass")?;
        masses.push((mass, line));
        Ok(())
    })?;
    if masses.is_empty() {
        return Err(InputError::file(
            path,
            "no masses: the file is empty or holds only comments; expected one mass (kg) per node",
        ));
    }
    Ok(masses)
}

/// A table of rows `t, v₁, …, v_width` read from a `[[load]]` or `[[motion]]` table file.
#[derive(Clone, Debug, PartialEq)]
pub struct TableFile {
    /// The times (s), strictly increasing.
    pub times: Vec<f64>,
    /// The values, `width` per row.
    pub values: Vec<f64>,
}

/// Reads a table file: rows `t, c₁, …` with `columns` (e.g. `["fx", "fy"]`) after `t`,
/// in `unit`, strictly increasing in `t`. A first line of names (a CSV header such as
/// `t,fx,fy`) is skipped; any other line that is not numbers is an error.
pub fn read_table<R: BufRead>(
    reader: R,
    path: &Path,
    columns: &[&str],
    unit: &str,
) -> Result<TableFile, InputError> {
    let mut table = TableFile {
        times: Vec::new(),
        values: Vec::new(),
    };
    let row = format!("`t {}` (s, then {unit})", columns.join(" "));
    let mut previous_line = 0;
    read_records(reader, path, "table rows", |line, record| {
        let names = (0..record.len()).all(|k| record.field(k).parse::<f64>().is_err());
        if table.times.is_empty() && previous_line == 0 && names {
            previous_line = line;
            return Ok(());
        }
        if record.len() != 1 + columns.len() {
            return Err(FieldError::line(format!(
                "found {}; a row is {row}",
                fields(record.len())
            )));
        }
        let t = record.number(0, "t")?;
        if let Some(&before) = table.times.last() {
            if t <= before {
                return Err(FieldError::at(
                    0,
                    format!(
                        "t = {t} s is not after t = {before} s on line {previous_line}: rows \
                         must be in increasing t"
                    ),
                ));
            }
        }
        for (k, name) in columns.iter().enumerate() {
            let value = record.number(k + 1, name)?;
            table.values.push(value);
        }
        table.times.push(t);
        previous_line = line;
        Ok(())
    })?;
    if table.times.is_empty() {
        return Err(InputError::file(
            path,
            format!("no rows: the file is empty or holds only comments; expected rows {row}"),
        ));
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::{read_nodes, read_springs, split_fields};
    use std::io::BufReader;
    use std::path::Path;

    /// Lines cut anywhere by the reader's buffer (a character, a `\r\n`, a field, a
    /// comment cut in two) read exactly as from one whole buffer: the same records, lines
    /// and error messages.
    #[test]
    fn lines_cut_by_the_buffer_read_as_whole_ones() {
        let path = Path::new("cut.txt");
        let springs: [&[u8]; 6] = [
            "\u{feff}0 1 100.0\r\n# comment with ünïcödé\n1,2, 2.5e3 ,\n\n  2\t3 7 # tail ü\n3 4 1.25"
                .as_bytes(),
            b"0 1 100\n1 2 x\n",
            b"0 1 100\n1 2 1 0.5\n",
            b"0 1 100\n1 -2 1\n",
            "0 1 100\n1 2 1\n2 3 \u{e9}t\u{e9}\n".as_bytes(),
            b"0 1 100\n\xff\xfe 2 1\n",
        ];
        for bytes in springs {
            let whole = format!("{:?}", read_springs(bytes, path));
            for capacity in 1..=24 {
                let cut = format!(
                    "{:?}",
                    read_springs(BufReader::with_capacity(capacity, bytes), path)
                );
                assert_eq!(cut, whole, "capacity {capacity}: {bytes:?}");
                // The hash is handed every byte once, in order, wherever the cuts are.
                let mut hashed = Vec::new();
                let read = super::read_spring_columns(
                    BufReader::with_capacity(capacity, bytes),
                    path,
                    |b| hashed.extend_from_slice(b),
                );
                if read.is_ok() {
                    assert_eq!(hashed, bytes, "capacity {capacity}");
                }
            }
        }
        let nodes = "0.0 -0.0\r\n0.1, 2\n# é\n3 4";
        let whole = read_nodes(nodes.as_bytes(), path).unwrap();
        assert_eq!(whole.positions, [0.0, -0.0, 0.1, 2.0, 3.0, 4.0]);
        assert_eq!(whole.lines, [1, 2, 4]);
        for capacity in 1..=12 {
            let cut = read_nodes(BufReader::with_capacity(capacity, nodes.as_bytes()), path);
            assert_eq!(cut.unwrap(), whole, "capacity {capacity}");
        }
    }

    /// A `#` ends the data wherever it is (right after a field, after a trailing comma,
    /// at the start), a `\r` is a separator, and the errors keep their columns.
    #[test]
    fn a_comment_ends_the_data_wherever_it_starts() {
        let path = Path::new("comments.txt");
        let springs = read_springs(
            &b"0 1 100#c\n1 2 5,# x\n# only\n   # x\n2 3 7,\r\n"[..],
            path,
        )
        .unwrap();
        let read: Vec<_> = springs
            .iter()
            .map(|s| (s.i, s.j, s.stiffness, s.line))
            .collect();
        assert_eq!(read, [(0, 1, 100.0, 1), (1, 2, 5.0, 2), (2, 3, 7.0, 5)]);
        let error = |text: &[u8]| read_springs(text, path).unwrap_err().to_string();
        assert_eq!(
            error(b"0 1 100\n1,,2 # x\n"),
            "comments.txt:2: empty field at column 3: separate fields by one comma and/or spaces"
        );
        assert_eq!(
            error(b"0 1 100\n1 2 x#3\r\n"),
            "comments.txt:2:5: stiffness k `x` is not a number; expected a decimal such as 1.5 \
             or -2e-3"
        );
    }

    /// The eight-bytes-at-a-time search finds the first `\n` wherever it is, among bytes
    /// of every value (a borrow from a `\n` runs into the bytes after it, not before).
    #[test]
    fn newline_is_found_where_position_finds_it() {
        let mut state = 0x1234_5678_9abc_def0_u64;
        for length in 0..40 {
            for _ in 0..2_000 {
                let bytes: Vec<u8> = (0..length)
                    .map(|_| {
                        state = state
                            .wrapping_mul(6_364_136_223_846_793_005)
                            .wrapping_add(1_442_695_040_888_963_407);
                        [b'\n', 0x0b, 0x09, 0x8a, 0x00, 0xff, (state >> 33) as u8]
                            [(state >> 60) as usize % 7]
                    })
                    .collect();
                let expected = bytes.iter().position(|&b| b == b'\n');
                assert_eq!(super::newline(&bytes), expected, "{bytes:?}");
            }
        }
    }

    /// The springs by columns are [`read_springs`]' records taken apart, and the errors
    /// the same: random files of 3- and 4-column lines, comments, blank lines, bad fields
    /// and column counts that change.
    #[test]
    fn spring_columns_are_the_records_taken_apart() {
        use super::{read_spring_columns, SpringColumns};
        let path = Path::new("springs.txt");
        let pieces = [
            "0", "1", "12", "3.0", "-1", "1.5", "2e3", "x", "nan", "1e400", " ", " ", ",", "\t",
        ];
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut read, mut refused) = (0, 0);
        for _ in 0..5_000 {
            let mut text = String::new();
            let columns = 3 + (next() % 2) as usize;
            for _ in 0..(next() % 6) {
                match next() % 10 {
                    0 => text.push_str("# a comment\n"),
                    1 => text.push('\n'),
                    2 => {
                        // A line of random pieces.
                        for _ in 0..(next() % 6) {
                            text.push_str(pieces[(next() % pieces.len() as u64) as usize]);
                            text.push(' ');
                        }
                        text.push('\n');
                    }
                    3 => text.push_str("0 1 2 3 4\n"),
                    _ => {
                        let fields: Vec<String> = (0..columns)
                            .map(|c| match c {
                                0 | 1 => (next() % 50).to_string(),
                                _ => format!("{}.{}", next() % 1000, next() % 10),
                            })
                            .collect();
                        text.push_str(&fields.join(" "));
                        text.push('\n');
                    }
                }
            }
            let records = read_springs(text.as_bytes(), path);
            let mut hashed = Vec::new();
            let by_columns =
                read_spring_columns(text.as_bytes(), path, |b| hashed.extend_from_slice(b));
            match (records, by_columns) {
                (Ok(records), Ok(by_columns)) => {
                    let rest_lengths: Option<Vec<f64>> =
                        records.iter().map(|s| s.rest_length).collect();
                    let expected = SpringColumns {
                        triples: records.iter().map(|s| (s.i, s.j, s.stiffness)).collect(),
                        rest_lengths,
                        lines: records.iter().map(|s| s.line).collect(),
                    };
                    assert_eq!(by_columns, expected, "{text:?}");
                    assert_eq!(hashed, text.as_bytes());
                    read += 1;
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "{text:?}");
                    refused += 1;
                }
                (a, b) => panic!("{text:?}: {a:?} vs {b:?}"),
            }
        }
        assert!(read > 500 && refused > 500, "{read} {refused}");
    }

    /// Where the eight-bytes-at-a-time scan answers, it gives the byte-by-byte scan's
    /// span, at every position of random lines (fields that end at the line's end, at a
    /// separator, at any other byte) of every length around eight bytes; and it answers
    /// for the fields of a springs file.
    /// A line of 1 to `longest` bytes drawn from `alphabet`, from the generator `state`
    /// (a 64-bit LCG, a multiply-rotate mix a byte).
    fn random_line(state: &mut u64, alphabet: &[u8], longest: usize) -> Vec<u8> {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let length = 1 + (*state >> 58) as usize % longest;
        let mut pick = *state;
        (0..length)
            .map(|_| {
                pick = pick.rotate_left(7).wrapping_mul(0x2545_f491_4f6c_dd1d);
                alphabet[(pick >> 40) as usize % alphabet.len()]
            })
            .collect()
    }

    #[test]
    fn eight_byte_scan_is_the_byte_scan() {
        use super::Span;
        let alphabet = b"0123456789012345678901234567890123456789..--e ,#\t\xc3\xa9\x00";
        let mut state = 0x5851_f42d_4c95_7f2d_u64;
        let mut answered = 0;
        for _ in 0..300_000 {
            let line = random_line(&mut state, alphabet, 24);
            for start in 0..line.len() {
                if let Some(fast) = Span::scan_eight(&line, start) {
                    assert_eq!(fast, Span::scan_bytes(&line, start), "{line:?} at {start}");
                    answered += 1;
                }
            }
        }
        assert!(answered > 100_000, "{answered}");
        for field in ["0", "1234567", "-1", "1000.0", "0.5", "-7654321.7654321"] {
            for line in [
                field.to_string(),
                format!("{field} 1"),
                format!("{field}\r"),
            ] {
                assert!(Span::scan_eight(line.as_bytes(), 0).is_some(), "{line:?}");
            }
        }
    }

    /// The fast path's value of `text` read as one field: `None` where it does not answer
    /// (or `text` is not one field).
    fn short_decimal(text: &[u8]) -> Option<f64> {
        let text = std::str::from_utf8(text).ok()?;
        let mut spans = Vec::new();
        split_fields(text, &mut spans).ok()?;
        match spans[..] {
            [span] if (span.start, span.end) == (0, text.len()) => span.short_decimal(),
            _ => None,
        }
    }

    /// The fast path gives `str::parse`'s bits wherever it answers, and answers for the
    /// plain decimals that networks are written in.
    #[test]
    fn short_decimals_read_to_the_same_bits_as_parse() {
        let mut texts: Vec<String> = [
            "0",
            "-0",
            "0.",
            ".5",
            "-.5",
            "100",
            "1.5",
            "-2.25",
            "0.1",
            "0.3",
            "2.675",
            "9007199254740992",
            "9007199254740993",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "1234567890123456789",
            "12345678901234567890",
            "1e5",
            "+1",
            "",
            "-",
            ".",
            "1.2.3",
            "1,5",
            "nan",
            "inf",
            "0x10",
            "1_0",
        ]
        .map(String::from)
        .to_vec();
        // Random decimals of every length and scale (a fixed linear congruential sequence).
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..200_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let digits = 1 + (state >> 59) as usize % 19;
            let mantissa = (state >> 3) % 10_u64.pow(digits as u32);
            let mut text = format!("{mantissa:0digits$}");
            let point = (state >> 40) as usize % (digits + 2);
            if point <= digits {
                text.insert(point, '.');
            }
            if state & 1 == 1 {
                text.insert(0, '-');
            }
            texts.push(text);
        }
        let mut answered = 0;
        for text in &texts {
            if let Some(fast) = short_decimal(text.as_bytes()) {
                let parsed: f64 = text.parse().expect("a decimal the fast path read");
                assert_eq!(fast.to_bits(), parsed.to_bits(), "`{text}`");
                answered += 1;
            }
        }
        for plain in [
            "0",
            "-0",
            "100",
            "1.5",
            "-2.25",
            "0.1",
            "9007199254740992",
            ".5",
        ] {
            assert!(short_decimal(plain.as_bytes()).is_some(), "`{plain}`");
        }
        for other in [
            "9007199254740993",
            "1e5",
            "+1",
            "",
            "-",
            ".",
            "1.2.3",
            "nan",
            "1_0",
        ] {
            assert!(short_decimal(other.as_bytes()).is_none(), "`{other}`");
        }
        assert!(answered > 100_000, "{answered}");
    }

    /// Every field of random lines of digits, points, signs, exponents, commas and spaces
    /// reads as `str::parse` reads it: a number to the same bits (an error where that is no
    /// finite number), a plain-digits index to `parse::<usize>`'s value.
    #[test]
    fn fields_read_as_parse_reads_them() {
        use super::{Record, Span};
        let alphabet = b"0123456789012345678901234567890123456789..--+eE ,_x";
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut spans: Vec<Span> = Vec::new();
        let mut read = (0, 0);
        for _ in 0..100_000 {
            let bytes = random_line(&mut state, alphabet, 30);
            let line: String = bytes.iter().map(|&b| char::from(b)).collect();
            let Ok(data) = split_fields(&line, &mut spans) else {
                continue;
            };
            let record = Record {
                text: &line[..data],
                spans: &spans,
            };
            for (k, span) in spans.iter().enumerate() {
                let field = &line[span.start..span.end];
                match field.parse::<f64>() {
                    Ok(v) if v.is_finite() => {
                        let number = record.number(k, "x").expect(field);
                        assert_eq!(number.to_bits(), v.to_bits(), "`{field}`");
                        read.0 += 1;
                    }
                    _ => assert!(record.number(k, "x").is_err(), "`{field}`"),
                }
                if let Some(index) = span.digits_only() {
                    assert_eq!(field.parse::<usize>(), Ok(index), "`{field}`");
                    assert_eq!(record.index(k, "i").unwrap(), index, "`{field}`");
                    read.1 += 1;
                }
            }
        }
        assert!(read.0 > 50_000 && read.1 > 20_000, "{read:?}");
    }
}

//! The RGB pixels of one picture, in buffers whose memory is already mapped.
//!
//! A picture of the 40 × 40 sheet is 2 MB of pixels. Filled for the first time, fresh
//! memory took 0.3–1.5 ms of page faults (about 500 faults of 4 KiB; measured in process
//! on `springnet run` of the sheet, 6 pictures on 2 threads), against 0.05 ms for a
//! buffer used before: three of the run's six pictures paid it, and a chart larger than
//! the buffer it took grew it into fresh memory again. So buffers come in whole
//! [`UNIT`]s, at most [`KEPT`] are kept for the next picture while a drawing is under way
//! ([`Pixels::release`]), and [`prepare`] maps them on an idle-priority thread before the
//! drawing starts (while a run reads its input and steps), unless the drawing has started
//! already.
//!
//! Huge pages were tried, and dropped: `madvise(MADV_HUGEPAGE)` on this machine's kernel
//! gave no huge page and made a first fill take 6–12 ms (the kernel's compaction).

/// The unit of a buffer's capacity: a picture of up to 1,048,576 pixels (900 × 1165)
/// takes one unit of 3 MiB.
const UNIT: usize = 3 << 20;

/// Buffers kept: one per drawing thread, the snapshots' shared frame, and one over.
const KEPT: usize = 4;

static KEPT_BUFFERS: std::sync::Mutex<Vec<Vec<u8>>> = std::sync::Mutex::new(Vec::new());

/// Whether a drawing has taken a buffer since the last [`Pixels::release`]: [`prepare`]
/// then has nothing left to speed up, and only competes with it.
static DRAWING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Drawings ended ([`Pixels::release`]): a [`prepare`] for a drawing that has ended (its
/// thread got a core only after it) makes nothing that would be kept for no one.
static RELEASES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The drawing a [`prepare`] called now readies: the next one to end.
pub(crate) fn next_drawing() -> usize {
    RELEASES.load(std::sync::atomic::Ordering::Acquire)
}

fn kept() -> std::sync::MutexGuard<'static, Vec<Vec<u8>>> {
    KEPT_BUFFERS.lock().unwrap_or_else(|e| e.into_inner())
}

/// A buffer of at least `len` bytes of capacity, in whole units.
fn buffer(len: usize) -> Vec<u8> {
    Vec::with_capacity(len.max(1).div_ceil(UNIT) * UNIT)
}

/// Maps `count` buffers of one unit (at most [`KEPT`] are kept), so that the first
/// pictures of `drawing` ([`next_drawing`]) find them ready; nothing once it has started.
pub(crate) fn prepare(count: usize, drawing: usize) {
    use std::sync::atomic::Ordering;
    for _ in 0..count.min(KEPT) {
        if DRAWING.load(Ordering::Acquire) || RELEASES.load(Ordering::Acquire) != drawing {
            return;
        }
        // Only a speed-up: where memory is short it is not made (an allocation that fails
        // would abort the run, hostile trial 10 D1: `ulimit -v 36000`).
        let mut bytes = Vec::new();
        if bytes.try_reserve_exact(UNIT).is_err() {
            return;
        }
        // Written once: each page is mapped now, not in the drawing.
        bytes.resize(UNIT, 255);
        let mut kept = kept();
        if kept.len() >= KEPT {
            return;
        }
        kept.push(bytes);
    }
}

/// The 8-bit RGB pixels of one picture, white to start with, in a buffer kept for the
/// next picture (the module's text).
pub(crate) struct Pixels(Vec<u8>);

impl Pixels {
    /// `len` bytes of white (255).
    pub(crate) fn white(len: usize) -> Self {
        let mut bytes = Self::taken(len);
        bytes.resize(len, 255);
        Self(bytes)
    }

    /// A copy of `pixels` (the snapshots' shared frame, [`super::shape::FrameCache`]).
    pub(crate) fn copy_of(pixels: &[u8]) -> Self {
        let mut bytes = Self::taken(pixels.len());
        bytes.extend_from_slice(pixels);
        Self(bytes)
    }

    /// An empty buffer that holds `len` bytes: a kept one, or a new one in whole units.
    fn taken(len: usize) -> Vec<u8> {
        DRAWING.store(true, std::sync::atomic::Ordering::Release);
        let taken = {
            let mut kept = kept();
            // One that holds `len` without growing into fresh memory, if there is one.
            let fits = kept.iter().position(|b| b.capacity() >= len);
            fits.map(|k| kept.swap_remove(k))
        };
        let mut bytes = taken.unwrap_or_else(|| buffer(len));
        bytes.clear();
        bytes
    }

    /// Frees the kept buffers (at the end of a drawing).
    pub(crate) fn release() {
        kept().clear();
        RELEASES.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
        DRAWING.store(false, std::sync::atomic::Ordering::Release);
    }
}

impl Drop for Pixels {
    fn drop(&mut self) {
        let mut kept = kept();
        if kept.len() < KEPT {
            kept.push(std::mem::take(&mut self.0));
        }
    }
}

impl std::fmt::Debug for Pixels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Pixels({} bytes)", self.0.len())
    }
}

impl std::ops::Deref for Pixels {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        &self.0
    }
}

impl std::ops::DerefMut for Pixels {
    fn deref_mut(&mut self) -> &mut [u8] {
        &mut self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One test for the shared pool, so that no other test empties it midway.
    #[test]
    fn kept_and_prepared_buffers_come_back_white_at_the_size_asked_without_growing() {
        // Painted, dropped (kept), taken again smaller and larger: white every time.
        for len in [300, 120, 900, UNIT + 5, 64] {
            let mut pixels = Pixels::white(len);
            assert_eq!(pixels.len(), len);
            assert!(pixels.iter().all(|&v| v == 255), "len {len}");
            assert_eq!(pixels.0.capacity() % UNIT, 0, "len {len}");
            pixels.iter_mut().for_each(|v| *v = 7);
        }
        let before = kept().len();
        prepare(2, next_drawing());
        assert_eq!(
            kept().len(),
            before,
            "a drawing is under way: nothing prepared"
        );
        let ended = next_drawing();
        Pixels::release();
        prepare(2, ended);
        assert!(kept().is_empty(), "for a drawing that has ended: nothing");
        prepare(2, next_drawing());
        assert_eq!(kept().len(), 2);
        let (a, b) = (Pixels::white(2_113_200), Pixels::white(1_973_700));
        // Both prepared buffers taken: neither picture's memory is fresh.
        assert!(kept().is_empty());
        assert_eq!((a.0.capacity(), b.0.capacity()), (UNIT, UNIT));
        assert!(a.iter().chain(b.iter()).all(|&v| v == 255));
        // A copy takes a kept buffer too, and holds exactly what it copied.
        let painted: Vec<u8> = (0..1_973_700).map(|k| (k % 251) as u8).collect();
        drop(b);
        let copy = Pixels::copy_of(&painted);
        assert_eq!(copy.0.capacity(), UNIT, "the kept buffer, not a fresh one");
        assert_eq!(&copy[..], &painted[..]);
        drop((a, copy));
        Pixels::release();
        assert!(kept().is_empty());
    }
}

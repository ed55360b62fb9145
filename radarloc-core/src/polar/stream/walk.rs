//! The table walk of [`StreamingConverter`]: which pixels a row makes
//! final, in the table's order, one cursor per symmetry image (the module
//! docs of [`super`] say why the order never needs a step back).

use super::super::lut::{Image, LutEntry, Sample, IMAGES};
use super::super::sample::{bilinear, tap_rows};
use super::StreamingConverter;

/// One entry of an image's order, as the walk sees it.
enum Step {
    /// Past the table's end.
    End,
    /// An entry the walk does not write for this image.
    Skip,
    /// A pixel the walk writes, and where it samples.
    Walk(Sample),
}

impl StreamingConverter<'_, '_> {
    /// Emits every pixel whose taps are final once slot `k` is here: its
    /// power is `current`, or the kept previous row (`None`: a filled slot).
    pub(super) fn convert(&mut self, k: u16, current: Option<&[u8]>) {
        let last = self.lut.geometry().azimuths - 1;
        let n = self.lut.len();
        for (i, image) in IMAGES.iter().enumerate() {
            let mut t = self.cursor.get(i).copied().unwrap_or(n);
            // Entries the walk does not write (a repeated image of a pixel on
            // a diagonal or axis, an exception) are passed over without
            // computing where they sample: most of the turn's boundary
            // entries are such, and decoding them cost row 0 and the last
            // row 3× a mean row on a Cortex-M4.
            loop {
                let sample = match self.step(image, i, t) {
                    Step::End => break,
                    Step::Skip => {
                        t += 1;
                        continue;
                    }
                    Step::Walk(s) => s,
                };
                if k == 0 && sample.row < 0 {
                    // Between row −1 and row 0: now (zero below row 0) or,
                    // with crossover, at the end of the turn.
                    if !self.crossover {
                        self.put(&sample, k, current);
                    }
                } else if k == last || sample.row < i32::from(k) {
                    // Final now; at the last row, what is left lies between
                    // it and row 0 / zero.
                    self.put(&sample, k, current);
                } else {
                    break;
                }
                t += 1;
            }
            if k == 0 {
                if let Some(d) = self.deferred.get_mut(i) {
                    *d = t;
                }
            }
            if k == last && self.crossover {
                for t0 in 0..self.deferred.get(i).copied().unwrap_or(0) {
                    if let Step::Walk(s) = self.step(image, i, t0) {
                        self.put(&s, k, current);
                    }
                }
            }
            if let Some(c) = self.cursor.get_mut(i) {
                *c = t;
            }
        }
        self.convert_exceptions(k, current);
    }

    /// Entry `t` of image `i`'s order: past the end, not walked, or walked
    /// and where it samples.
    fn step(&self, image: &Image, i: usize, t: usize) -> Step {
        let Some(e) = self.lut.entry_in_order(image, t) else {
            return Step::End;
        };
        if !self.walks(e, i) {
            return Step::Skip;
        }
        match self.lut.sample(e, i, self.crossover) {
            Some(s) => Step::Walk(s),
            None => Step::Skip,
        }
    }

    /// Whether the walk writes image `i` of `e` (a distinct pixel, not an
    /// exception); the others never hold a cursor back.
    fn walks(&self, e: LutEntry, i: usize) -> bool {
        self.lut.distinct(e) & (1 << i) != 0 && !self.lut.is_exception(e, i, self.crossover)
    }

    /// Writes the exceptions whose second tap row is row `k`.
    fn convert_exceptions(&mut self, k: u16, current: Option<&[u8]>) {
        let last = self.lut.geometry().azimuths - 1;
        for x in 0..self.lut.exception_count() {
            let Some(s) = self
                .lut
                .exception(x)
                .filter(|x| x.applies(self.crossover))
                .and_then(|x| self.lut.exception_sample(&x))
            else {
                continue;
            };
            // Between rows r and r + 1: final at r + 1; below row 0 or past the
            // last row: at row 0 without crossover, else at the end of the turn.
            let ready = match u16::try_from(s.row) {
                Ok(r) if r < last => r + 1,
                Ok(_) => last,
                Err(_) if self.crossover => last,
                Err(_) => 0,
            };
            if ready == k {
                self.put(&s, k, current);
            }
        }
    }

    /// Writes the pixel of `s` into the back image; its taps are rows `k`
    /// (`current`, or the kept previous row), `k − 1` or 0.
    fn put(&mut self, s: &Sample, k: u16, current: Option<&[u8]>) {
        let bins = usize::from(self.lut.geometry().range_bins);
        let (prev, first) = self.rows.split_at_checked(bins).unwrap_or((&[], &[]));
        let row = |idx: u16| -> Option<&[u8]> {
            if idx == k {
                Some(current.unwrap_or(prev))
            } else if idx.checked_add(1) == Some(k) {
                Some(prev)
            } else if idx == 0 {
                Some(first)
            } else {
                None // cannot happen: the table order guarantees both taps are here
            }
        };
        let (lo, hi) = tap_rows(s.row, self.lut.geometry().azimuths, self.crossover);
        let value = bilinear(lo.and_then(row), hi.and_then(row), s);
        let at = s.index.checked_add(self.back * self.pixels);
        if let Some(px) = at.and_then(|at| self.images.get_mut(at)) {
            *px = value;
        }
    }
}

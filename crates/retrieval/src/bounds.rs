//! A lower bound of the first pass's distance, so that a search of a large index computes the
//! exact distance only of the rows that can be among its candidates.
//!
//! Most of the first pass's work is the EGI: its distance is the best of four flips of the
//! query, four sums over its cells, more than the five histogram parts together. The bound is
//! the weighted distance with the EGI's term left out: the histogram parts are the exact ones,
//! and it is made by the same float operations as the distance (each monotone for finite
//! weights ≥ 0), so it is at most the distance, bit for bit. A row whose bound exceeds the
//! candidates' worst distance is never a candidate, and a bounded search returns what the full
//! scan returns. The bound reads a copy of the rows without their EGI bytes (128 of 290 bytes
//! per row in the default layout), so it also reads less memory.
//!
//! Leaving the EGI out is the whole bound. A tighter one, adding the distance between the
//! EGIs' sums over the orbits of the flips (which every flip keeps), scored about 700 rows per
//! query instead of 1,200 on 10⁵ synthetic objects (`crates/pgindex/benches/scale.rs`): the
//! exact distances it spares take a fraction of a millisecond, less than reading its 84 more
//! bytes per row.

use std::ops::Range;

use morphoseg_mesh::descriptors::{DescriptorLayout, Part};
use rayon::prelude::*;

use crate::distance::{Geometry, Prepared, sad, weigh};
use crate::index::{Candidate, SearchError, keep_best, score};
use crate::sections::{IndexCatalog, IndexObjects};

/// An index's object rows without their EGI bytes, made once per index (one parallel pass
/// over the rows) for [`crate::index::search_bounded`].
#[derive(Clone, Debug)]
pub struct RowBounds {
    bound: HistogramBound,
    short_rows: Vec<u8>,
}

impl RowBounds {
    /// The shortened rows of `objects`, rows of `layout`.
    #[must_use]
    pub fn new(objects: &IndexObjects, layout: &DescriptorLayout) -> Self {
        let bound = HistogramBound::new(layout);
        let short_rows = bound.shorten(&objects.rows, layout.len());
        Self { bound, short_rows }
    }

    /// Refuses bounds whose size does not fit the index (bounds of another index of as many
    /// objects pass: they are the caller's to keep with their index).
    pub(crate) fn check(&self, catalog: &IndexCatalog) -> Result<(), SearchError> {
        let expected = HistogramBound::new(&catalog.object_layout).len * catalog.entries.len();
        if self.short_rows.len() != expected {
            return Err(SearchError::Inconsistent(format!(
                "the row bounds hold {} bytes, and {} objects need {expected}",
                self.short_rows.len(),
                catalog.entries.len()
            )));
        }
        Ok(())
    }

    /// The first pass over the rows whose bound can reach the candidates: the rows with the
    /// lowest bounds (at least `candidates` of them) are scored first; the worst of their
    /// best `candidates` distances then bounds which other rows can compete.
    pub(crate) fn first_pass(
        &self,
        geometry: &Geometry,
        rows: &[u8],
        query_bytes: &[u8],
        query: &Prepared,
        weights: &[f32; 6],
        candidates: usize,
    ) -> Vec<Candidate> {
        let row_len = geometry.len();
        let query_short = self.bound.shorten(query_bytes, row_len);
        let bounds: Vec<f32> = self
            .short_rows
            .par_chunks_exact(self.bound.len.max(1))
            .map(|stored| weigh(&self.bound.parts(&query_short, stored), weights))
            .collect();
        let row = |entry: usize| &rows[entry * row_len..(entry + 1) * row_len];
        let within = |low: f32, high: f32| {
            bounds
                .par_iter()
                .enumerate()
                .filter(|(_, b)| b.total_cmp(&low).is_gt() && b.total_cmp(&high).is_le())
                .map(|(entry, _)| score(geometry, query, weights, entry, row(entry)))
                .collect::<Vec<_>>()
        };
        let cutoff = at_least(&bounds, candidates);
        let mut scored = keep_best(within(f32::NEG_INFINITY, cutoff), candidates);
        if let Some(&(worst, _, _)) = scored.last() {
            scored.extend(within(cutoff, worst));
        }
        keep_best(scored, candidates)
    }
}

/// A value that at least `count` of `values` (finite, ≥ 0) do not exceed, and few more: the
/// top of the narrowest of 2¹⁶ classes by leading float bits (under 1 % wide) that reaches
/// `count`. Selecting the `count`-th value of a million would cost more than the scoring it
/// spares.
pub(crate) fn at_least(values: &[f32], count: usize) -> f32 {
    const SHIFT: u32 = 16;
    let class = |v: f32| {
        if v > 0.0 {
            (v.to_bits() >> SHIFT) as usize
        } else {
            0
        }
    };
    let histogram = values
        .par_chunks(1 << 16)
        .fold(
            || vec![0usize; 1 << (32 - SHIFT)],
            |mut histogram, chunk| {
                for &v in chunk {
                    histogram[class(v)] += 1;
                }
                histogram
            },
        )
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(&b).for_each(|(a, b)| *a += b);
            a
        })
        .unwrap_or_default();
    let mut seen = 0;
    for (top, &n) in histogram.iter().enumerate() {
        seen += n;
        if seen >= count {
            // The largest float of this class (finite values' classes end below infinity).
            return f32::from_bits((((top + 1) << SHIFT) - 1) as u32);
        }
    }
    f32::INFINITY
}

/// Where each histogram part lies in a row without its EGI.
#[derive(Clone, Debug)]
struct HistogramBound {
    /// Per part in the shortened row (the EGI's is empty).
    ranges: [Range<usize>; 6],
    /// The EGI's bytes in a full row.
    egi: Range<usize>,
    len: usize,
}

impl HistogramBound {
    /// For descriptors of `layout`.
    fn new(layout: &DescriptorLayout) -> Self {
        let mut next = 0;
        let ranges = Part::ALL.map(|part| {
            let start = next;
            if part != Part::Egi {
                next += layout.range(part).len();
            }
            start..next
        });
        Self {
            ranges,
            egi: layout.range(Part::Egi),
            len: next,
        }
    }

    /// `rows` (of `row_len` bytes each) without their EGI bytes, one after the other.
    fn shorten(&self, rows: &[u8], row_len: usize) -> Vec<u8> {
        let mut short = vec![0u8; rows.len() / row_len.max(1) * self.len];
        short
            .par_chunks_exact_mut(self.len.max(1))
            .zip(rows.par_chunks_exact(row_len.max(1)))
            .for_each(|(short, row)| {
                let (before, after) = short.split_at_mut(self.egi.start);
                before.copy_from_slice(&row[..self.egi.start]);
                after.copy_from_slice(&row[self.egi.end..]);
            });
        short
    }

    /// Per part, the distance [`crate::distance::Geometry::parts`] measures between the full
    /// rows of two shortened ones, with the EGI's taken as 0.
    fn parts(&self, query: &[u8], stored: &[u8]) -> [f32; 6] {
        std::array::from_fn(|p| {
            let range = self.ranges[p].clone();
            sad(&query[range.clone()], &stored[range]) as f32 / 255.0
        })
    }
}

#[cfg(test)]
mod tests;

//! Where in its tile a shadow view's casters can write depth: a coarse cell mask, so the
//! renderer clears only those cells instead of the whole tile.
//!
//! Consumes a view's `clip_from_world` (f64), its tile edge and its casters' world AABBs;
//! produces a [`Footprint`]: [`CELLS`]×[`CELLS`] cells per tile, bit `x` of row `y` set where a
//! caster's projected box (grown by [`MARGIN_TEXELS`]) touches cell `(x, y)`.
//!
//! Invariant the renderer keeps with it (`render::shadow::depth`): a tile's texels outside the
//! cells its last render marked hold the clear value, so the next render of the same tile
//! clears last frame's cells ∪ this frame's and nothing else; a tile whose last footprint is
//! unknown (new, moved, drawn over) is cleared whole.
//!
//! Why: on lavapipe a tile clear costs about 0.75 ns per texel (a clear triangle) or 0.4 ns
//! (`LoadOp::Clear` of the whole atlas), as much as the casters themselves, while the bench
//! scene's casters (unit cubes) cover a few per cent of a 2048² spot tile or cascade.
//!
//! Conservative: a box with a corner at or behind a perspective view's eye plane (`w ≤ 0`)
//! marks the whole tile, so a footprint never misses a texel a caster can rasterize.

use glam::{DMat4, DVec4, Vec3};

/// Cells per tile axis (one `u32` of bits per row).
pub const CELLS: u32 = 32;
/// Texels a projected box is grown by on every side before it is rounded out to cells:
/// covers rasterization rules and the f32 matrices the GPU draws with (rebased to the render
/// origin) against the f64 ones here.
pub const MARGIN_TEXELS: f64 = 2.0;

/// The cells of a tile that casters may have written (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Footprint(pub [u32; CELLS as usize]);

impl Footprint {
    /// Every cell: the whole tile.
    pub const FULL: Footprint = Footprint([u32::MAX; CELLS as usize]);
    /// No cell.
    pub const EMPTY: Footprint = Footprint([0; CELLS as usize]);

    /// Marks cells `x0..x1` × `y0..y1` (clamped to the grid).
    pub fn mark(&mut self, x0: u32, y0: u32, x1: u32, y1: u32) {
        let (x1, y1) = (x1.min(CELLS), y1.min(CELLS));
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let bits = (u32::MAX >> (CELLS - (x1 - x0))) << x0;
        for row in &mut self.0[y0 as usize..y1 as usize] {
            *row |= bits;
        }
    }

    pub fn union(self, o: Footprint) -> Footprint {
        let mut out = self;
        for (a, b) in out.0.iter_mut().zip(o.0) {
            *a |= b;
        }
        out
    }

    pub fn is_empty(&self) -> bool {
        self.0.iter().all(|&r| r == 0)
    }

    /// Whether cell `(x, y)` is marked.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < CELLS && y < CELLS && self.0[y as usize] >> x & 1 == 1
    }

    /// The marked cells as rectangles `[x0, y0, x1, y1)` in cells, at most `max` of them
    /// (`max ≥ 1`): the runs of each row, a run extended downward while the next rows have the
    /// same run, covering exactly the marked cells. When that gives more than `max`, the same
    /// on the grid coarsened 2× per axis (a coarse cell marked where any of its cells is),
    /// and so on: more texels cleared, fewer draws (on lavapipe each draw has a fixed cost).
    pub fn rects(&self, max: usize) -> Vec<[u32; 4]> {
        let mut grid = *self;
        let mut scale = 1;
        loop {
            let out = grid.exact_rects(CELLS / scale);
            if out.len() <= max.max(1) || scale == CELLS {
                return out
                    .into_iter()
                    .map(|r| r.map(|c| (c * scale).min(CELLS)))
                    .collect();
            }
            grid = grid.coarsened();
            scale *= 2;
        }
    }

    /// Cells `(x, y)` marked where any of `(2x, 2y) … (2x + 1, 2y + 1)` is.
    fn coarsened(&self) -> Footprint {
        let mut out = Footprint::EMPTY;
        for y in 0..CELLS as usize / 2 {
            let row = self.0[2 * y] | self.0[2 * y + 1];
            let mut bits = 0u32;
            for x in 0..CELLS / 2 {
                if row >> (2 * x) & 3 != 0 {
                    bits |= 1 << x;
                }
            }
            out.0[y] = bits;
        }
        out
    }

    /// [`Footprint::rects`] without coarsening, on the first `n` rows and columns.
    fn exact_rects(&self, n: u32) -> Vec<[u32; 4]> {
        let mut out: Vec<[u32; 4]> = Vec::new();
        // Rectangles still open at the previous row: (x0, x1, index into out).
        let mut open: Vec<(u32, u32, usize)> = Vec::new();
        for y in 0..n {
            let row = self.0[y as usize];
            let mut next_open = Vec::new();
            let mut x = 0;
            while x < n {
                if row >> x & 1 == 0 {
                    x += 1;
                    continue;
                }
                let start = x;
                while x < n && row >> x & 1 == 1 {
                    x += 1;
                }
                match open.iter().find(|o| o.0 == start && o.1 == x) {
                    Some(&(_, _, i)) => {
                        out[i][3] = y + 1;
                        next_open.push((start, x, i));
                    }
                    None => {
                        out.push([start, y, x, y + 1]);
                        next_open.push((start, x, out.len() - 1));
                    }
                }
            }
            open = next_open;
        }
        out
    }
}

/// The footprint in a `size`-texel tile of boxes `(lo, hi)` drawn with `clip_from_world`
/// (reverse-Z, wgpu NDC: x right, y up; tile texel `(ndc.x/2 + ½, ½ − ndc.y/2)·size`).
pub fn caster_footprint(
    clip_from_world: &DMat4,
    size: u32,
    boxes: impl IntoIterator<Item = (Vec3, Vec3)>,
) -> Footprint {
    let mut out = Footprint::EMPTY;
    let size_f = f64::from(size.max(1));
    let cell = size_f / f64::from(CELLS);
    for (lo, hi) in boxes {
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut behind = false;
        for c in 0..8 {
            let p = DVec4::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
                1.0,
            );
            let q = *clip_from_world * p;
            if q.w <= 1e-9 || !q.w.is_finite() || !q.x.is_finite() || !q.y.is_finite() {
                behind = true;
                break;
            }
            let t = [
                (q.x / q.w * 0.5 + 0.5) * size_f,
                (0.5 - q.y / q.w * 0.5) * size_f,
            ];
            for a in 0..2 {
                min[a] = min[a].min(t[a]);
                max[a] = max[a].max(t[a]);
            }
        }
        if behind {
            return Footprint::FULL;
        }
        let to_cell = |t: f64, up: bool| {
            let c = if up {
                (t / cell).ceil()
            } else {
                (t / cell).floor()
            };
            c.clamp(0.0, f64::from(CELLS)) as u32
        };
        out.mark(
            to_cell(min[0] - MARGIN_TEXELS, false),
            to_cell(min[1] - MARGIN_TEXELS, false),
            to_cell(max[0] + MARGIN_TEXELS, true),
            to_cell(max[1] + MARGIN_TEXELS, true),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rects_cover_exactly_the_marked_cells() {
        let mut f = Footprint::EMPTY;
        f.mark(2, 3, 5, 7);
        f.mark(10, 0, 11, 1);
        f.mark(4, 6, 9, 9);
        f.mark(30, 30, 40, 40);
        let rects = f.rects(64);
        let mut back = Footprint::EMPTY;
        let mut cells = 0;
        for r in &rects {
            back.mark(r[0], r[1], r[2], r[3]);
            cells += (r[2] - r[0]) * (r[3] - r[1]);
        }
        assert_eq!(back, f);
        let marked: u32 = f.0.iter().map(|r| r.count_ones()).sum();
        assert_eq!(cells, marked, "rectangles overlap: {rects:?}");
        assert_eq!(Footprint::FULL.rects(1), vec![[0, 0, CELLS, CELLS]]);
        assert!(Footprint::EMPTY.rects(4).is_empty());
        // Over the limit: a coarser grid, still covering every marked cell.
        for max in [1, 2, 3, 5] {
            let coarse = f.rects(max);
            assert!(coarse.len() <= max, "{max}: {coarse:?}");
            let mut back = Footprint::EMPTY;
            for r in &coarse {
                back.mark(r[0], r[1], r[2], r[3]);
            }
            assert_eq!(back.union(f), back, "{max}: {coarse:?}");
        }
        assert_eq!(f.rects(1), vec![[0, 0, 32, 32]]);
    }

    #[test]
    fn a_box_marks_the_cells_it_projects_to_and_its_margin() {
        // Orthographic, 64 m across: x, y ∈ [−32, 32] → NDC; 2048 texels, 64 per cell.
        let clip = DMat4::from_cols(
            DVec4::new(1.0 / 32.0, 0.0, 0.0, 0.0),
            DVec4::new(0.0, 1.0 / 32.0, 0.0, 0.0),
            DVec4::new(0.0, 0.0, -0.01, 0.0),
            DVec4::new(0.0, 0.0, 0.5, 1.0),
        );
        let f = caster_footprint(
            &clip,
            2048,
            [(Vec3::new(0.5, 0.5, -0.5), Vec3::new(1.5, 1.5, 0.5))],
        );
        // x: 0.5..1.5 m → texels 1040..1072 (±2): cells 16..17; y flipped: texels 976..1008.
        let rects = f.rects(8);
        assert_eq!(rects, vec![[16, 15, 17, 16]]);
        // On a cell edge, the margin reaches the neighbour.
        let f = caster_footprint(
            &clip,
            2048,
            [(Vec3::new(0.0, -1.0, -0.5), Vec3::new(1.0, 0.0, 0.5))],
        );
        assert_eq!(f.rects(8), vec![[15, 15, 17, 17]]);
    }

    #[test]
    fn a_box_behind_a_perspective_eye_marks_the_whole_tile() {
        // Looking along −Z: w = −z.
        let clip = DMat4::from_cols(
            DVec4::X,
            DVec4::Y,
            DVec4::new(0.0, 0.0, 0.0, -1.0),
            DVec4::new(0.0, 0.0, 0.1, 0.0),
        );
        let front = caster_footprint(
            &clip,
            512,
            [(
                Vec3::new(-0.1, -0.1, -5.0),
                Vec3::splat(0.1) - Vec3::Z * 4.0,
            )],
        );
        assert!(!front.is_empty() && front != Footprint::FULL);
        let across = caster_footprint(&clip, 512, [(Vec3::splat(-1.0), Vec3::splat(1.0))]);
        assert_eq!(across, Footprint::FULL);
    }
}

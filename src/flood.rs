//! Flood fills on binary pixel grids, the one implementation the engine has:
//! connected components (4- or 8-connected) and the holes of a mask. The
//! silhouette library, the scorer's training glyphs, Stage 1's connectivity
//! seed and Stage 2's contours and counters all call these.
//!
//! Grids are row-major, `width × height`. Components are numbered in raster
//! order of their first pixel, whatever order the fill visits them in, so
//! every caller sees the same labels.

/// The label of a pixel that is in no component.
pub(crate) const NONE: u32 = u32::MAX;

/// Which neighbours join pixels into one component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Neighbours {
    /// Left, right, up and down.
    Four,
    /// The four and the diagonals.
    Eight,
}

/// The connected components of a mask.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Components {
    /// Per pixel, its component, or [`NONE`] off the mask.
    pub(crate) labels: Vec<u32>,
    /// Pixels per component.
    pub(crate) sizes: Vec<usize>,
    /// Whether a component has a pixel on the grid's edge.
    pub(crate) on_edge: Vec<bool>,
}

/// The components of the pixels where `mask` is true. A mask of the wrong
/// length, or an empty grid, has none.
pub(crate) fn components(mask: &[bool], width: usize, height: usize, neighbours: Neighbours) -> Components {
    const UNSET: u32 = u32::MAX - 1;
    let n = width * height;
    if n == 0 || mask.len() != n {
        return Components {
            labels: vec![NONE; mask.len()],
            ..Components::default()
        };
    }
    // Labels on the grid framed by one pixel that is never in a component:
    // neighbours are fixed offsets, with no bounds test and no division per
    // pixel.
    let pw = width + 2;
    let mut label = vec![NONE; pw * (height + 2)];
    for y in 0..height {
        let (src, dst) = (
            &mask[y * width..][..width],
            &mut label[(y + 1) * pw + 1..][..width],
        );
        for (l, &m) in dst.iter_mut().zip(src) {
            if m {
                *l = UNSET;
            }
        }
    }
    // Offsets from the pixel up and to the left of the one filled from.
    let eight = [0, 1, 2, pw, pw + 2, 2 * pw, 2 * pw + 1, 2 * pw + 2];
    let four = [1, pw, pw + 2, 2 * pw + 1];
    let ring: &[usize] = match neighbours {
        Neighbours::Four => &four,
        Neighbours::Eight => &eight,
    };
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    let mut next = 0u32;
    for y in 0..height {
        for x in 0..width {
            let start = (y + 1) * pw + x + 1;
            if label[start] != UNSET {
                continue;
            }
            let mut count = 0usize;
            label[start] = next;
            stack.push(start);
            while let Some(i) = stack.pop() {
                count += 1;
                // `i` is inside the frame, so `i - pw - 1` does not wrap.
                for &o in ring {
                    let j = i - pw - 1 + o;
                    if label[j] == UNSET {
                        label[j] = next;
                        stack.push(j);
                    }
                }
            }
            sizes.push(count);
            next += 1;
        }
    }
    let mut labels = Vec::with_capacity(n);
    for y in 0..height {
        labels.extend_from_slice(&label[(y + 1) * pw + 1..][..width]);
    }
    let mut on_edge = vec![false; sizes.len()];
    let edge = (0..width)
        .flat_map(|x| [x, (height - 1) * width + x])
        .chain((0..height).flat_map(|y| [y * width, y * width + width - 1]));
    for i in edge {
        if let Some(e) = on_edge.get_mut(labels[i] as usize) {
            *e = true;
        }
    }
    Components {
        labels,
        sizes,
        on_edge,
    }
}

/// `mask` with its holes filled: the pixels off the mask that the grid's
/// edge cannot reach through 4-connected pixels off the mask become true.
pub(crate) fn fill_holes(mask: &[bool], width: usize, height: usize) -> Vec<bool> {
    let paper: Vec<bool> = mask.iter().map(|&m| !m).collect();
    let c = components(&paper, width, height, Neighbours::Four);
    mask.iter()
        .zip(&c.labels)
        .map(|(&m, &l)| m || c.on_edge.get(l as usize).is_some_and(|e| !e))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let w = rows[0].len();
        let mask = rows.iter().flat_map(|r| r.bytes().map(|b| b == b'#')).collect();
        (mask, w, rows.len())
    }

    #[test]
    fn components_are_numbered_in_raster_order_and_diagonals_join_only_eight() {
        let (m, w, h) = grid(&["#..#", ".#..", "...#"]);
        let four = components(&m, w, h, Neighbours::Four);
        assert_eq!(four.sizes, vec![1, 1, 1, 1]);
        assert_eq!(four.labels[0], 0);
        assert_eq!(four.labels[3], 1);
        let eight = components(&m, w, h, Neighbours::Eight);
        assert_eq!(eight.sizes, vec![2, 1, 1]);
        assert_eq!(eight.labels[5], 0, "the diagonal joins the first");
        assert_eq!(eight.on_edge, vec![true, true, true]);
        assert_eq!(eight.labels[1], NONE);
    }

    #[test]
    fn a_ring_has_its_hole_filled_and_an_open_cup_does_not() {
        let (ring, w, h) = grid(&[".....", ".###.", ".#.#.", ".###.", "....."]);
        let filled = fill_holes(&ring, w, h);
        assert!(filled[2 * w + 2]);
        assert_eq!(filled.iter().filter(|&&f| f).count(), 9);
        let (cup, w, h) = grid(&[".....", ".#.#.", ".#.#.", ".###.", "....."]);
        assert_eq!(fill_holes(&cup, w, h), cup);
        let (m, w, h) = grid(&["#.#", "###"]);
        assert_eq!(fill_holes(&m, w, h), m, "paper on the edge is no hole");
    }

    #[test]
    fn a_mask_of_the_wrong_size_has_no_components() {
        let c = components(&[true; 5], 2, 2, Neighbours::Four);
        assert!(c.sizes.is_empty());
        assert_eq!(c.labels, vec![NONE; 5]);
    }
}

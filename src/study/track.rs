//! Modes followed across the steps of a sweep: between neighbouring steps
//! the pairs of modes most alike are linked (greedily, most alike first) and
//! share a branch id; a mode linked to none starts a new branch.

/// Pairs less alike than this are not linked (a MAC of 0.5: the shapes
/// share less than half their energy-weighted direction).
pub const LINK_THRESHOLD: f64 = 0.5;

/// Branch ids along one line of steps. `sizes[s]` is the number of modes at
/// step s; `similarity(s, a, b)` ∈ [0, 1] compares mode a of step s − 1
/// with mode b of step s. Ids count from 0 in order of first appearance.
pub fn track_line(sizes: &[usize], similarity: impl Fn(usize, usize, usize) -> f64) -> Vec<Vec<usize>> {
    let mut ids: Vec<Vec<usize>> = Vec::with_capacity(sizes.len());
    let mut next = 0;
    for (s, &n) in sizes.iter().enumerate() {
        let mut here: Vec<Option<usize>> = vec![None; n];
        if s > 0 {
            let previous = &ids[s - 1];
            let mut pairs: Vec<(f64, usize, usize)> = (0..previous.len())
                .flat_map(|a| (0..n).map(move |b| (a, b)))
                .map(|(a, b)| (similarity(s, a, b), a, b))
                .filter(|&(sim, _, _)| sim >= LINK_THRESHOLD)
                .collect();
            pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
            let mut taken = vec![false; previous.len()];
            for (_, a, b) in pairs {
                if !taken[a] && here[b].is_none() {
                    taken[a] = true;
                    here[b] = Some(previous[a]);
                }
            }
        }
        ids.push(
            here.into_iter()
                .map(|id| {
                    id.unwrap_or_else(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect(),
        );
    }
    ids
}

/// Likeness of two modes known only by their frequencies (Hz), for steps
/// whose shapes cannot be compared: 1 at equal frequency, falling to the
/// link threshold at 2 % apart.
pub fn frequency_similarity(fa: f64, fb: f64) -> f64 {
    let relative = (fa - fb).abs() / fa.abs().max(fb.abs());
    LINK_THRESHOLD.powf(relative / 0.02)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two modes whose frequencies cross between steps keep their ids when
    /// the similarity follows the shapes (here: a given shape label), and a
    /// mode with no match starts a new branch.
    #[test]
    fn crossing_modes_keep_their_ids() {
        // Shapes per step, in ascending frequency: A and B swap at step 1;
        // C appears at step 2.
        let shapes = [vec!['A', 'B'], vec!['B', 'A'], vec!['C', 'B', 'A']];
        let sizes: Vec<usize> = shapes.iter().map(Vec::len).collect();
        let ids = track_line(&sizes, |s, a, b| if shapes[s - 1][a] == shapes[s][b] { 0.95 } else { 0.1 });
        assert_eq!(ids, [vec![0, 1], vec![1, 0], vec![2, 1, 0]]);
    }

    /// The greedy pairing links the most alike pair first: mode 0 of step 1
    /// is alike to both earlier modes (0.8 to mode 0, 0.9 to mode 1) and takes
    /// mode 1's id; mode 1 of step 1 (0.7 to mode 0) then takes mode 0's.
    #[test]
    fn most_alike_pair_links_first() {
        let sim = [[0.8, 0.7], [0.9, 0.2]]; // sim[a][b]: a of step 0, b of step 1
        let ids = track_line(&[2, 2], |_, a, b| sim[a][b]);
        assert_eq!(ids[1], [1, 0]);
    }

    #[test]
    fn frequency_similarity_halves_at_two_percent() {
        assert_eq!(frequency_similarity(400.0, 400.0), 1.0);
        assert!((frequency_similarity(400.0, 400.0 / 0.98) - LINK_THRESHOLD).abs() < 1e-12);
        assert!(frequency_similarity(400.0, 440.0) < 0.1);
    }
}

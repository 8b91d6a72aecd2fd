//! What the chart concludes: the Pareto front (no other point is both faster and more accurate) and
//! the headline (per method, the cheapest point that meets an RMSE target).

use super::Row;

/// Indices of the points not dominated in (time, error), both minimised, ordered by time. A point is
/// dominated when another is no worse in both and better in one; of identical points the first is kept.
/// Points with a non-finite coordinate are never on the front.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).filter(|&i| points[i].0.is_finite() && points[i].1.is_finite()).collect();
    order.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0).then(points[a].1.total_cmp(&points[b].1)).then(a.cmp(&b)));
    let mut best = f64::INFINITY;
    let mut front = Vec::new();
    for i in order {
        // Sorted by time, so a point is on the front exactly when it beats every faster point's error.
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// The headline for one (scene, specular model, method): its cheapest point with RMSE ≤ the target,
/// or, where none meets it, its most accurate point (so "none" says how close it came).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Headline {
    pub scene: String,
    pub specular: String,
    pub method: String,
    /// Index into the rows of the cheapest point within the target, if any.
    pub cheapest: Option<usize>,
    /// Index of the point with the lowest RMSE.
    pub most_accurate: usize,
}

/// Headlines in the order the groups first appear in `rows`.
pub fn cheapest_within(rows: &[Row], target: f64) -> Vec<Headline> {
    let mut out: Vec<Headline> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let pos = out.iter().position(|h| h.scene == r.scene && h.specular == r.specular && h.method == r.method);
        let h = match pos {
            Some(p) => &mut out[p],
            None => {
                out.push(Headline {
                    scene: r.scene.clone(),
                    specular: r.specular.clone(),
                    method: r.method.clone(),
                    cheapest: None,
                    most_accurate: i,
                });
                out.last_mut().expect("just pushed")
            }
        };
        if r.rmse < rows[h.most_accurate].rmse {
            h.most_accurate = i;
        }
        if r.rmse <= target && h.cheapest.is_none_or(|c| r.frame_ms < rows[c].frame_ms) {
            h.cheapest = Some(i);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_keeps_only_undominated_points_in_time_order() {
        let pts = [(3.0, 1.0), (1.0, 5.0), (2.0, 2.0), (2.5, 3.0), (4.0, 1.0), (1.0, 6.0), (f64::NAN, 0.0), (2.0, 2.0)];
        // (2.5, 3) is beaten by (2, 2); (4, 1) ties (3, 1) on error but is slower; (1, 6) loses to
        // (1, 5); the NaN point is excluded; the duplicate (2, 2) keeps its first copy.
        assert_eq!(pareto_front(&pts), vec![1, 2, 0]);
        assert!(pareto_front(&[]).is_empty());
        assert_eq!(pareto_front(&[(1.0, 1.0)]), vec![0]);
    }
}

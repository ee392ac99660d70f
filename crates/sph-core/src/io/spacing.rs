//! How a particle file carries the particles' lattice spacing Δx, the unit of the surface
//! settings (`sph mesh --cell/--radius`).
//!
//! Written as data: in PLY the one-row element `sph` with `float spacing` after `vertex`, in
//! legacy VTK the dataset field `spacing`; raw XYZ holds positions only (`sph run` writes the
//! spacing into the summary.json beside its frames). The readers return it as
//! [`PlyParticles::spacing`](super::PlyParticles::spacing).
//!
//! Files of earlier versions of `sph run` carry it only as a comment, `spacing 0.005 m` (a
//! PLY comment line, or a part of the VTK title, whose parts are joined by `; `). The readers
//! still take it from there when the file holds no data for it: those runs' frames can be
//! meshed as before, without --spacing.

/// Whether `s` can be a spacing: finite and positive.
pub fn plausible(s: f32) -> bool {
    s.is_finite() && s > 0.0
}

/// The spacing noted in comments as earlier versions wrote it: `spacing 0.01 m`.
pub fn from_comments(comments: &[String]) -> Option<f32> {
    comments.iter().flat_map(|c| c.split("; ")).find_map(|c| {
        c.strip_prefix("spacing ")
            .and_then(|s| s.trim_end_matches(" m").trim().parse::<f32>().ok())
            .filter(|s| plausible(*s))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_comment_of_earlier_versions_is_read() {
        assert_eq!(
            from_comments(&["frame 3".into(), "spacing 0.0125 m".into()]),
            Some(0.0125)
        );
        assert_eq!(
            from_comments(&["sph particles; frame 3; spacing 0.02 m; backend gpu".into()]),
            Some(0.02)
        );
        assert_eq!(from_comments(&["spacing fine".into()]), None);
        assert_eq!(from_comments(&["spacing -1 m".into()]), None);
    }
}

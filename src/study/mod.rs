//! Parameter studies: every combination of some varied scenario keys
//! solved, with one normal-mode analysis shared by all the combinations that
//! differ only in what the complex step takes as parameters (friction and
//! dampers).
//!
//! Data flows `--vary` arguments ([`vary`]) → the grid of combinations,
//! grouped by their structural values and optionally sharded ([`plan`]) →
//! one `Analysis` per group and parallel complex solves ([`sweep`]) → the
//! CSV table ([`table`]) with modes followed across steps ([`track`]) → the
//! plots ([`plot`]). The threshold of one key ([`threshold`]) and the
//! paper's studies ([`paper`], against the data in [`published`]) share
//! analyses by structure (`solver::analysis::cache`).
pub mod paper;
pub mod plan;
pub mod plot;
pub mod published;
pub mod sweep;
pub mod table;
pub mod threshold;
pub mod track;
pub mod vary;

//! The command line's one error type: the library's errors as they are, with
//! the flag put in front where an argument was refused. Every error prints as
//! one line (`main` adds `error: `).

use crate::export::frames::FramesError;
use crate::export::inp::InpError;
use crate::export::solution::ReadError;
use crate::output::OutputError;
use crate::render::RenderError;
use crate::solver::analysis::band::BandError;
use crate::solver::analysis::normal_modes::ModesError;
use crate::solver::analysis::AnalysisError;
use crate::solver::model::constraints::ConstraintError;
use crate::solver::model::ModelError;
use crate::solver::scenario::ScenarioError;
use crate::study::paper::PaperError;
use crate::study::plan::PlanError;
use crate::study::plot::PlotError;
use crate::study::table::TableError;
use crate::study::threshold::SearchError;
use crate::study::vary::VaryError;

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// An argument refused: the flag, then why (the library's message reads
    /// after it).
    #[error("{flag} {reason}")]
    Argument { flag: &'static str, reason: String },
    /// A refusal the command itself words (a missing choice, conflicting
    /// arguments, an interrupted run).
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Scenario(ScenarioError),
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Modes(#[from] ModesError),
    #[error(transparent)]
    Constraint(#[from] ConstraintError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Frames(#[from] FramesError),
    #[error(transparent)]
    Inp(#[from] InpError),
    #[error(transparent)]
    Solution(#[from] ReadError),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Paper(#[from] PaperError),
}

impl CliError {
    pub fn argument(flag: &'static str, reason: impl std::fmt::Display) -> CliError {
        CliError::Argument { flag, reason: reason.to_string() }
    }
}

/// A bad `key=value` override came from `--set`.
impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> CliError {
        match e {
            ScenarioError::UnknownKey { .. } | ScenarioError::BadOverride(_) => CliError::argument("--set", e),
            other => CliError::Scenario(other),
        }
    }
}

impl From<BandError> for CliError {
    fn from(e: BandError) -> CliError {
        CliError::argument("--band", e)
    }
}

impl From<VaryError> for CliError {
    fn from(e: VaryError) -> CliError {
        CliError::argument("--vary", e)
    }
}

impl From<PlanError> for CliError {
    fn from(e: PlanError) -> CliError {
        match e {
            PlanError::BadShard(_) => CliError::argument("--shard", e),
            PlanError::Scenario(s) => s.into(),
            other => CliError::argument("--vary", other),
        }
    }
}

impl From<SearchError> for CliError {
    fn from(e: SearchError) -> CliError {
        CliError::argument("--param", e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's messages name no flag; the command line puts the flag
    /// where an argument was refused, and passes every other error through.
    #[test]
    fn flags_are_named_by_the_command_line() {
        let e: CliError = ScenarioError::BadOverride("k".into()).into();
        assert_eq!(e.to_string(), "--set expects key=value, got `k`");
        let e: CliError = BandError::Syntax("x".into()).into();
        assert_eq!(e.to_string(), "--band expects MIN:MAX in Hz with 0 <= MIN < MAX, got `x`");
        let e: CliError = PlanError::BadShard("3/2".into()).into();
        assert_eq!(e.to_string(), "--shard expects K/N with 1 <= K <= N, got `3/2`");
        let e: CliError =
            ScenarioError::Field { field: "sleeper.k_v".into(), message: "must be positive, got -1".into() }.into();
        assert_eq!(e.to_string(), "scenario field `sleeper.k_v`: must be positive, got -1");
    }
}

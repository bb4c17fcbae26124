//! Analysis of finished runs: the statistics, the regression gate against a committed
//! baseline, and the HTML report. Reads run folders and summaries; never runs trials.
//!
//! Layout (one job per module, imports point one way: `gate` uses `stats` and `format`,
//! `report` uses `format`, and `gate` and `report` never import each other):
//! - [`stats`]: exact one-sided binomial / hypergeometric / Fisher tails.
//! - [`format`](mod@format): how numbers and text are printed in the gate's report and the page.
//! - [`gate`]: the baseline file, the settings diff, the verdict and its text report.
//! - [`report`]: the self-contained HTML page of one run or several side by side.

pub mod format;
pub mod gate;
pub mod report;
pub mod stats;

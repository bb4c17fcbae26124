//! `grasp-harness report`: one self-contained HTML page about one run, or several runs side
//! by side (a baseline against a change), with inline SVG plots drawn by plotters.
//!
//! The page needs nothing from the network and runs no script: it opens offline and can be
//! attached as a CI artifact. Plots: the outcome map (top view of the table), the success
//! rate per bin of every sampled parameter with Wilson 95% intervals and trial counts, the
//! outcome breakdown, the candidate histogram and the sweep's rejection reasons, and for
//! dynamic runs the distributions of the measured columns that decide outcomes with the
//! scene's thresholds. A header per run and a table of the worst trials (with the `replay`
//! command of each) complete it.
//!
//! `trials.csv` is streamed row by row ([`csv::Reader::deserialize`]), so memory is bounded
//! whatever the number of trials: the map keeps a deterministic sample of at most
//! [`data::MAP_POINT_LIMIT`] points (the smallest hashes of the trial index, so runs of the same
//! size show the same trials), the measured-column histograms keep at most
//! [`data::MEASURE_SAMPLE_LIMIT`] values per column, and the page says when either sampled.
//! Counts (outcomes, candidates, rejections, bins) are always exact.
//!
//! Bin edges of the rate plots come from the scene's distribution ranges (`[cylinder]` of
//! the scene text recorded in `run.json`, with the run's `--set` overrides applied), joined
//! over all runs, so runs of the same scene share bins; a range that is missing or empty
//! falls back to the data's min/max (an extra streaming pass). The per-bin counts are
//! embedded in the page as JSON (`<script type="application/json" id="bins">`) and
//! returned in [`data::ReportInfo`].
//!
//! Modules, in data-flow order: [`run_folder`] (run.json, the recorded scene, trials.csv
//! streamed and checked) → [`data`] (bins, tallies, samples, worst trials) → [`plots`]
//! (plotters primitives and the grouped-bar chart) and the figures [`map`], [`rates`],
//! [`bars`], [`measures`] → [`page`] (the HTML, and [`page::write_report`]).

pub mod bars;
pub mod data;
pub mod map;
pub mod measures;
pub mod page;
pub mod plots;
pub mod rates;
pub mod run_folder;

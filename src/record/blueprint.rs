//! The default layout a recording opens with.

use super::{CLASP_FOLLOW, CLASP_SERIES, ERRORS, FINGERS, LOG, REPORT, WORLD};

/// The default layout: the whole cell on the left; on the right a view that follows the clasp
/// up close (B's gripper and fingers, A's probe, the contacts with their forces, the
/// misalignment arrows), the per-clasp results as a table (with the report text in a tab),
/// and the calibration error and finger series. The viewer opens playing the half second
/// before the first clasp's readings, looped, so the first thing a reviewer sees is a clasp.
pub(super) fn blueprint(first_clasp_s: Option<f64>, close_up: &[String]) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        DataframeView, Horizontal, Spatial3DView, Tabs, TextDocumentView, TextLogView, TimeSeriesView, Vertical,
    };
    let close_up = Spatial3DView::new("clasp up close")
        .with_origin(CLASP_FOLLOW)
        .with_contents(close_up.iter().map(String::as_str));
    let collapsed = rerun::blueprint::components::PanelState::Collapsed;
    let mut time = rerun::blueprint::TimePanel::new().with_timeline("sim_time").with_state(collapsed);
    if let Some(t) = first_clasp_s {
        time = time
            .with_time_selection(
                rerun::time::TimeInt::from_secs((t - 0.5).max(0.0))..=rerun::time::TimeInt::from_secs(t),
            )
            .with_loop_mode(rerun::blueprint::components::LoopMode::Selection)
            .with_play_state(rerun::blueprint::components::PlayState::Playing);
    }
    rerun::blueprint::Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("cell").with_origin(WORLD).into(),
            Vertical::new([
                close_up.into(),
                Tabs::new([
                    DataframeView::new("clasps").with_origin(CLASP_SERIES).into(),
                    TextDocumentView::new("report").with_origin(REPORT).into(),
                    TextLogView::new("log").with_origin(LOG).into(),
                ])
                .into(),
                Horizontal::new([
                    TimeSeriesView::new("calibration error").with_origin(ERRORS).into(),
                    TimeSeriesView::new("fingers (mm)").with_origin(FINGERS).into(),
                ])
                .into(),
            ])
            .with_row_shares([0.45, 0.3, 0.25])
            .into(),
        ])
        .with_column_shares([0.55, 0.45]),
    )
    .with_blueprint_panel(rerun::blueprint::BlueprintPanel::new().with_state(collapsed))
    .with_selection_panel(rerun::blueprint::SelectionPanel::new().with_state(collapsed))
    .with_time_panel(time)
}

//! The progress bar on stderr (off with --no-progress or when stderr is not a
//! terminal).

use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::args::Args;
use crate::run::{RunPlan, Shared};

/// How often the progress bar is redrawn.
const PROGRESS_TICK: Duration = Duration::from_millis(200);

pub(crate) fn progress_bar(args: &Args, plan: &RunPlan) -> Option<ProgressBar> {
    if args.no_progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let (len, template) = match (args.requests, args.duration) {
        (Some(n), None) => (
            n,
            "{elapsed_precise} [{bar:30}] {pos}/{len} requests  {msg}",
        ),
        _ => (
            u64::try_from((plan.deadline - plan.start).as_millis()).unwrap_or(u64::MAX),
            "{elapsed_precise} [{bar:30}] {msg}",
        ),
    };
    let style = ProgressStyle::with_template(template)
        .ok()?
        .progress_chars("=> ");
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(style);
    Some(bar)
}

/// Redraws the bar until `stop` (bounded by the run's longest possible length).
pub(crate) async fn drive_progress(
    bar: ProgressBar,
    by_requests: bool,
    plan: Arc<RunPlan>,
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
) {
    let longest = (plan.deadline - plan.start) + plan.timeout + Duration::from_secs(10);
    let ticks = longest.as_millis() / PROGRESS_TICK.as_millis() + 1;
    for _ in 0..ticks {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        tokio::time::sleep(PROGRESS_TICK).await;
        let elapsed = plan.start.elapsed();
        let done = shared.done.load(Ordering::Relaxed);
        let errors = shared.errors.load(Ordering::Relaxed);
        let rps = done as f64 / elapsed.as_secs_f64().max(1e-9);
        if by_requests {
            bar.set_position(done);
        } else {
            bar.set_position(u64::try_from(elapsed.as_millis()).unwrap_or(u64::MAX));
        }
        bar.set_message(format!("{done} requests  {rps:.0} req/s  {errors} errors"));
    }
    bar.finish_and_clear();
}

//! Running a campaign from Python: the work on a helper thread while the calling thread
//! waits with the GIL released, checking for Ctrl-C and updating the progress display.

use super::campaign_error;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use quad_sim::experiment::campaign::{self as qc, CampaignError, RunRow};
use std::ops::{ControlFlow, Range};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the calling thread wakes up during a run to check for Ctrl-C and to update the
/// progress display.
const POLL: Duration = Duration::from_millis(100);

/// The progress display, in the Python package (`hybrid_attitude._progress.Progress`: tqdm
/// or a line on stderr); this side only tells it the counts.
struct Progress {
    display: Py<PyAny>,
    total: u64,
}

impl Progress {
    fn start(py: Python<'_>, name: &str, total: u64) -> PyResult<Self> {
        let display = py
            .import("hybrid_attitude._progress")?
            .getattr("Progress")?
            .call1((name, total))?;
        Ok(Self {
            display: display.unbind(),
            total,
        })
    }

    /// `done` runs finished (`method` "update" while running, "close" at the end).
    fn show(&self, py: Python<'_>, method: &str, done: u64) -> PyResult<()> {
        self.display
            .bind(py)
            .call_method1(method, (done, self.total))
            .map(drop)
    }
}

/// What interrupted the wait for a campaign, kept to be raised once its thread has stopped.
#[derive(Default)]
struct Stops {
    /// The first pending signal (Ctrl-C: `KeyboardInterrupt`).
    signal: Option<PyErr>,
    /// The first error of the progress display (not shown further).
    display: Option<PyErr>,
}

/// Wait for the campaign thread's result on `rx`, waking up every [`POLL`] (GIL released
/// in between) to check for signals (the first sets `stop`, which ends the campaign within a
/// run or so) and to show the `done` count on `bar` (a display error is raised at the end).
fn wait<T: Send>(
    py: Python<'_>,
    mut rx: mpsc::Receiver<Result<T, CampaignError>>,
    (done, stop): (&AtomicU64, &AtomicBool),
    bar: Option<&Progress>,
    stops: &mut Stops,
) -> Result<T, CampaignError> {
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(r) => return r,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(CampaignError::Threads("the campaign thread failed".into()));
            }
        }
        if stops.signal.is_none()
            && let Err(e) = py.check_signals()
        {
            stop.store(true, Ordering::Relaxed);
            stops.signal = Some(e);
        }
        if let Some(b) = bar
            && stops.display.is_none()
            && let Err(e) = b.show(py, "update", done.load(Ordering::Relaxed))
        {
            // Ctrl-C may land in the display's Python code: it stops the campaign too.
            if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                stop.store(true, Ordering::Relaxed);
                stops.signal.get_or_insert(e);
            } else {
                stops.display = Some(e);
            }
        }
    }
}

/// Run `ids` of `campaign` on `threads` threads (see [`in_background`]).
pub(super) fn run_range(
    py: Python<'_>,
    campaign: &qc::Campaign,
    ids: Range<u64>,
    threads: usize,
    progress: bool,
) -> PyResult<Vec<RunRow>> {
    let total = ids.end.saturating_sub(ids.start);
    in_background(py, campaign.name(), total, progress, |on_done| {
        campaign.run(ids, threads, &|_| on_done())
    })
}

/// Run `job` on a helper thread while this one waits (see [`wait`]): `job` calls the
/// `on_done` it is given once per finished unit of work (`total` of them, counted on the
/// progress display when `progress`); Ctrl-C makes `on_done` break, which stops the job,
/// and raises `KeyboardInterrupt`.
pub(super) fn in_background<T: Send>(
    py: Python<'_>,
    name: &str,
    total: u64,
    progress: bool,
    job: impl FnOnce(&(dyn Fn() -> ControlFlow<()> + Sync)) -> Result<T, CampaignError> + Send,
) -> PyResult<T> {
    let bar = progress
        .then(|| Progress::start(py, name, total))
        .transpose()?;
    let done = AtomicU64::new(0);
    let stop = AtomicBool::new(false);
    let mut stops = Stops::default();
    let result = std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        let (done, stop) = (&done, &stop);
        s.spawn(move || {
            let on_done = || {
                done.fetch_add(1, Ordering::Relaxed);
                if stop.load(Ordering::Relaxed) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            };
            let _ = tx.send(job(&on_done));
        });
        wait(py, rx, (done, stop), bar.as_ref(), &mut stops)
    });
    let closed = match &bar {
        Some(b) => b.show(py, "close", done.load(Ordering::Relaxed)),
        None => Ok(()),
    };
    if let Some(e) = stops.signal {
        return Err(e);
    }
    let value = result.map_err(campaign_error)?;
    closed?;
    if let Some(e) = stops.display {
        return Err(e);
    }
    Ok(value)
}

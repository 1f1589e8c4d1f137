//! Work beside the caller's thread, on a thread that is already running.
//!
//! A thread made when the work is handed over may not run for milliseconds: on this
//! project's 2-core machines the kernel often leaves a new thread on its parent's core
//! until the load balancer moves it. Measured there (200 hand-overs, each while the
//! parent kept its core busy): a new thread's first instruction came a median 1.8 ms
//! (90th percentile 3.7 ms) after `std::thread::spawn`, against 46 µs (63 µs) for a
//! thread that was already waiting on a condition variable. A `springnet run` of the
//! 40 × 40 sheet waited so for the thread of its reference equilibrium, and twice in
//! eight runs the two threads then shared one core for the whole set-up (3.1 ms became
//! 7.9 ms).
//!
//! So [`start`] makes one thread that waits for work, early (the command-line tool does
//! it first thing, long before a run needs it), and [`spawn`] hands work to it. Work
//! given while that thread is busy, or before it exists, goes to a thread of its own, as
//! before: it never waits for other work.

use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

type Job = Box<dyn FnOnce() + Send + 'static>;

/// The waiting thread: where work goes, and whether it is at work now.
struct Waiting {
    jobs: Sender<Job>,
    busy: Arc<std::sync::atomic::AtomicBool>,
}

static WAITING: Mutex<Option<Waiting>> = Mutex::new(None);

fn waiting() -> std::sync::MutexGuard<'static, Option<Waiting>> {
    WAITING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Makes the thread that waits for work, if there is none yet (or it has gone).
pub fn start() {
    let mut slot = waiting();
    if slot.is_some() {
        return;
    }
    let (jobs, inbox) = std::sync::mpsc::channel::<Job>();
    let busy = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = busy.clone();
    let made = std::thread::Builder::new()
        .name("springnet-beside".into())
        .spawn(move || {
            for job in inbox {
                job();
                flag.store(false, std::sync::atomic::Ordering::Release);
            }
        });
    if made.is_ok() {
        *slot = Some(Waiting { jobs, busy });
    }
}

/// Work handed over by [`spawn`]: its end is waited for with [`Self::wait_for`] and
/// [`Self::join`].
#[derive(Debug)]
pub struct Handle {
    done: Receiver<std::thread::Result<()>>,
    /// The job's outcome, once received.
    outcome: Option<std::thread::Result<()>>,
}

impl Handle {
    /// Whether the work is done, waiting at most `timeout` for it.
    pub fn wait_for(&mut self, timeout: Duration) -> bool {
        if self.outcome.is_some() {
            return true;
        }
        match self.done.recv_timeout(timeout) {
            Ok(outcome) => {
                self.outcome = Some(outcome);
                true
            }
            Err(RecvTimeoutError::Timeout) => false,
            // The job was dropped unrun: nothing left to wait for.
            Err(RecvTimeoutError::Disconnected) => {
                self.outcome = Some(Ok(()));
                true
            }
        }
    }

    /// Waits for the work to end; a panic in it goes on in the caller.
    pub fn join(mut self) {
        while !self.wait_for(Duration::from_secs(3600)) {}
        if let Some(Err(panic)) = self.outcome {
            std::panic::resume_unwind(panic);
        }
    }
}

/// Runs `job` beside the caller: on the waiting thread of [`start`] when it is idle,
/// else on a thread of its own.
pub fn spawn(job: impl FnOnce() + Send + 'static) -> Handle {
    let (tell, done) = std::sync::mpsc::channel();
    let job = move || {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
        let _ = tell.send(outcome);
    };
    let mut job: Option<Job> = Some(Box::new(job));
    {
        let mut slot = waiting();
        if let Some(waiting) = slot.as_ref() {
            use std::sync::atomic::Ordering;
            let idle = waiting
                .busy
                .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
                .is_ok();
            if idle {
                match waiting.jobs.send(job.take().expect("the job is here")) {
                    Ok(()) => {}
                    Err(returned) => {
                        // The thread is gone: forget it, and run the job as below.
                        job = Some(returned.0);
                        *slot = None;
                    }
                }
            }
        }
    }
    if let Some(job) = job {
        // The job reports its own end (and a panic) through `tell`. Where no thread can
        // be made it runs here, before `spawn` returns: later, but done (dropped unrun,
        // a reference search read as cut short by a stop that never came: hostile trial
        // 10).
        let shared = Arc::new(Mutex::new(Some(job)));
        let theirs = shared.clone();
        let made = std::thread::Builder::new()
            .name("springnet-beside".into())
            .spawn(move || {
                let job = theirs.lock().unwrap_or_else(|e| e.into_inner()).take();
                if let Some(job) = job {
                    job();
                }
            });
        if made.is_err() {
            let job = shared.lock().unwrap_or_else(|e| e.into_inner()).take();
            if let Some(job) = job {
                job();
            }
        }
    }
    Handle {
        done,
        outcome: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_runs_beside_and_is_joined_whether_the_waiting_thread_is_idle_or_busy() {
        start();
        let (gate, opened) = std::sync::mpsc::channel::<()>();
        let counter = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        // The first job holds the waiting thread until the gate opens; the second then
        // finds it busy and runs on a thread of its own, at once.
        let first = {
            let counter = counter.clone();
            spawn(move || {
                let _ = opened.recv();
                counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            })
        };
        let mut second = {
            let counter = counter.clone();
            spawn(move || {
                counter.fetch_add(10, std::sync::atomic::Ordering::SeqCst);
            })
        };
        assert!(second.wait_for(Duration::from_secs(10)));
        assert_eq!(counter.load(std::sync::atomic::Ordering::SeqCst), 10);
        gate.send(()).expect("the first job waits at the gate");
        first.join();
        second.join();
        assert_eq!(counter.load(std::sync::atomic::Ordering::SeqCst), 11);
    }

    #[test]
    fn a_panic_beside_goes_on_in_the_caller_at_join() {
        let handle = spawn(|| panic!("beside"));
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| handle.join()));
        let message = caught.expect_err("the panic comes back");
        assert_eq!(message.downcast_ref::<&str>(), Some(&"beside"));
    }
}

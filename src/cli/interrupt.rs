//! Ctrl-C while a command writes a folder (export, synth, apply, `--plot`):
//! the first SIGINT sets the run's [`Cancel`] token, the library stops between
//! files and removes its staged output, and the command exits 2 saying nothing
//! was written; a second SIGINT kills the process as usual. The hook lasts
//! while an [`Interrupt`] is held: once it is dropped, SIGINT takes its default
//! action again (it is not kept caught after the run).
//!
//! The library installs no handler (it takes the token, `#![forbid(unsafe_code)]`);
//! the handler is `signal-hook`'s, registered once per process: its conditional
//! default action (signal-hook's `flag::register_conditional_default`, the
//! "second Ctrl-C terminates" pattern of its documentation) is what makes a
//! SIGINT outside a run, or a second one inside, terminate as if uncaught.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use bengal_hp::output::Cancel;

/// The process's SIGINT flags, registered on the first [`Interrupt::arm`].
struct Hook {
    /// True while no run listens: SIGINT then takes its default action.
    idle: Arc<AtomicBool>,
    /// Set by the first SIGINT of a run (the run's [`Cancel`] flag); a SIGINT
    /// that finds it set takes the default action.
    pending: Arc<AtomicBool>,
}

fn hook() -> Option<&'static Hook> {
    static HOOK: OnceLock<Option<Hook>> = OnceLock::new();
    HOOK.get_or_init(|| {
        #[cfg(unix)]
        {
            use signal_hook::consts::SIGINT;
            use signal_hook::flag::{register, register_conditional_default};
            let h = Hook {
                idle: Arc::new(AtomicBool::new(true)),
                pending: Arc::new(AtomicBool::new(false)),
            };
            // Run in this order by the handler: the two default-action checks
            // read the flags before the third action sets `pending`.
            let ok = register_conditional_default(SIGINT, Arc::clone(&h.idle)).is_ok()
                && register_conditional_default(SIGINT, Arc::clone(&h.pending)).is_ok()
                && register(SIGINT, Arc::clone(&h.pending)).is_ok();
            ok.then_some(h)
        }
        #[cfg(not(unix))]
        {
            None
        }
    })
    .as_ref()
}

/// Ctrl-C stops the run while this is held ([`Interrupt::cancel`] is the
/// token to hand to the library); dropped, SIGINT terminates again.
#[derive(Debug)]
pub struct Interrupt {
    cancel: Cancel,
}

impl Interrupt {
    /// Starts listening for SIGINT. Where no handler can be installed the
    /// token is never set and Ctrl-C keeps its default action.
    pub fn arm() -> Self {
        match hook() {
            Some(h) => {
                h.pending.store(false, Ordering::SeqCst);
                h.idle.store(false, Ordering::SeqCst);
                Self {
                    cancel: Cancel::from_flag(Arc::clone(&h.pending)),
                }
            }
            None => Self {
                cancel: Cancel::default(),
            },
        }
    }

    /// The token the first SIGINT sets.
    pub fn cancel(&self) -> Cancel {
        self.cancel.clone()
    }
}

impl Drop for Interrupt {
    fn drop(&mut self) {
        if let Some(h) = hook() {
            h.idle.store(true, Ordering::SeqCst);
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    /// Runs `case` in a child copy of this test binary (so that a signal that
    /// terminates kills the child, not the test run) and returns its status.
    fn in_child(test: &str, case: &str) -> std::process::ExitStatus {
        std::process::Command::new(std::env::current_exe().unwrap())
            .args([test, "--exact", "--nocapture", "--test-threads", "1"])
            .env("BHP_INTERRUPT_CASE", case)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap()
    }

    fn raise() {
        // SAFETY: raise(3) with a valid signal number.
        unsafe { libc::raise(libc::SIGINT) };
    }

    /// Waits (bounded) for the signal's handler to have run.
    fn settle() {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }

    #[test]
    fn sigint_cancels_while_armed_and_terminates_after() {
        const NAME: &str = "cli::interrupt::tests::sigint_cancels_while_armed_and_terminates_after";
        match std::env::var("BHP_INTERRUPT_CASE").as_deref() {
            // Armed: the first SIGINT sets the token and the process lives;
            // dropped: the next SIGINT terminates it as if uncaught.
            Ok("after") => {
                let i = Interrupt::arm();
                let cancel = i.cancel();
                raise();
                settle();
                assert!(cancel.is_cancelled(), "the first SIGINT sets the token");
                drop(i);
                // A second run re-arms with a fresh token state.
                let j = Interrupt::arm();
                assert!(!j.cancel().is_cancelled());
                drop(j);
                raise();
                settle();
                std::process::exit(0);
            }
            // Armed: a second SIGINT terminates.
            Ok("twice") => {
                let i = Interrupt::arm();
                raise();
                settle();
                assert!(i.cancel().is_cancelled());
                raise();
                settle();
                std::process::exit(0);
            }
            Ok("once") => {
                let i = Interrupt::arm();
                raise();
                settle();
                std::process::exit(if i.cancel().is_cancelled() { 0 } else { 3 });
            }
            _ => {
                assert_eq!(in_child(NAME, "once").code(), Some(0));
                for case in ["after", "twice"] {
                    let s = in_child(NAME, case);
                    assert_eq!(s.signal(), Some(libc::SIGINT), "{case}: {s:?}");
                }
            }
        }
    }
}

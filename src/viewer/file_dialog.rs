//! Native file dialogs (rfd) on a thread of their own: a portal or zenity
//! dialog blocks its caller until the user answers, and the animation and the
//! solver replies must keep going meanwhile.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, TryRecvError};

/// What a dialog is picking.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// A scenario file to open.
    Scenario,
    /// The folder the exports go to.
    ExportFolder,
}

/// At most one open dialog, and its answer once given.
#[derive(Default)]
pub struct FileDialogs {
    pending: Option<(Pick, Receiver<Option<PathBuf>>)>,
}

impl FileDialogs {
    /// Opens a dialog starting in `start` unless one is already open;
    /// `wake` is called when the user has answered.
    pub fn open(&mut self, pick: Pick, start: &Path, wake: impl FnOnce() + Send + 'static) {
        if self.pending.is_some() {
            return;
        }
        let (tx, rx) = channel();
        let start = start.to_path_buf();
        let spawned = std::thread::Builder::new().name("railmodes file dialog".into()).spawn(move || {
            let dialog = rfd::FileDialog::new().set_directory(&start);
            let answer = match pick {
                Pick::Scenario => dialog.add_filter("scenario (TOML)", &["toml"]).pick_file(),
                Pick::ExportFolder => dialog.pick_folder(),
            };
            let _ = tx.send(answer);
            wake();
        });
        if spawned.is_ok() {
            self.pending = Some((pick, rx));
        }
    }

    /// The answer of the open dialog, once given: the path, or `None` when
    /// the user cancelled or no dialog could be shown (rfd tells the two
    /// apart only in its log).
    pub fn answer(&mut self) -> Option<(Pick, Option<PathBuf>)> {
        let (pick, rx) = self.pending.as_ref()?;
        let answer = match rx.try_recv() {
            Ok(path) => path,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => None,
        };
        let pick = *pick;
        self.pending = None;
        Some((pick, answer))
    }

    pub fn is_open(&self) -> bool {
        self.pending.is_some()
    }
}

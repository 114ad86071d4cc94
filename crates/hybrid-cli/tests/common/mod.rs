//! What the end-to-end tests share: the binary and its captured output.

#![allow(clippy::unwrap_used, dead_code)] // tests; each test file uses its own part

use assert_cmd::Command;

/// The `hybrid` binary of this build.
pub fn hybrid() -> Command {
    Command::cargo_bin("hybrid").unwrap()
}

/// A finished command: exit code (-1 if killed) and its output as text.
pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Run `cmd` to the end.
pub fn run(cmd: &mut Command) -> Out {
    let o = cmd.output().unwrap();
    Out {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8(o.stdout).unwrap(),
        stderr: String::from_utf8(o.stderr).unwrap(),
    }
}

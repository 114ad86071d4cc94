//! The wording of every kind of error, end to end: one line on stderr that names the file,
//! the field where there is one, says what is wrong and in which direction (reading or
//! writing), and, where it helps, what would be right.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{hybrid, run};

const SHORT: &str = r#"
name = "short"
duration_s = 0.05
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 90]
[[controllers]]
kind = "baseline"
"#;

/// One error line with exit `code`, holding every `want` and none of `not`.
fn says(args: &[&str], dir: &std::path::Path, code: i32, want: &[&str], not: &[&str]) {
    let o = run(hybrid().current_dir(dir).args(args));
    assert_eq!(o.code, code, "{args:?}\n{}", o.stderr);
    let line = o.stderr.trim_end();
    assert_eq!(line.lines().count(), 1, "{args:?}: {line}");
    assert!(line.starts_with("error: "), "{line}");
    for w in want {
        assert!(line.contains(w), "{args:?}: {line}\nlacks {w:?}");
    }
    for n in not {
        assert!(!line.contains(n), "{args:?}: {line}\nhas {n:?}");
    }
}

#[test]
fn every_error_kind_names_its_file_field_and_direction() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, text: &str| std::fs::write(d.join(name), text).unwrap();
    write("short.toml", SHORT);

    // Reading a scenario: missing file, TOML syntax (line and column), a field out of range
    // (the field path and what is allowed), an unknown key (the keys that are known).
    says(
        &["run", "absent.toml", "--no-log"],
        d,
        2,
        &["absent.toml"],
        &["writing"],
    );
    write("syntax.toml", "name = \"x\"\nduration_s = = 1\n");
    says(
        &["run", "syntax.toml", "--no-log"],
        d,
        2,
        &["syntax.toml", "line 2"],
        &[],
    );
    write(
        "field.toml",
        &SHORT.replace("duration_s = 0.05", "duration_s = -1"),
    );
    says(
        &["run", "field.toml", "--no-log"],
        d,
        2,
        &["field.toml: duration_s: must be > 0 (got -1)"],
        &[],
    );
    write(
        "key.toml",
        &SHORT.replace("[plant]", "[plant]\nmass_kilo = 1"),
    );
    says(
        &["run", "key.toml", "--no-log"],
        d,
        2,
        &["key.toml", "mass_kilo"],
        &[],
    );
    write(
        "delay.toml",
        &format!("{SHORT}[noise.attitude]\nkind = \"none\"\ndelay_s = 5000\n"),
    );
    says(
        &["run", "delay.toml", "--no-log"],
        d,
        2,
        &[
            "delay.toml",
            "noise.attitude.delay_s",
            "at most 1000000 plant steps",
        ],
        &["whole number"],
    );

    // Writing a log where it cannot go: the direction and the path, once.
    std::fs::write(d.join("blocker"), b"a file, not a directory").unwrap();
    let o = run(hybrid()
        .current_dir(d)
        .args(["run", "-q", "short.toml", "-o", "blocker/x.mcap"]));
    assert_eq!(o.code, 1, "{}", o.stderr);
    let line = o.stderr.trim_end();
    assert!(
        line.starts_with("error: writing blocker/x.mcap: "),
        "{line}"
    );
    assert_eq!(line.matches("blocker/x.mcap").count(), 1, "{line}");

    // Reading a log: not MCAP, cut short (reading, never writing).
    write("text.mcap", "not a log");
    says(
        &["run", "text.mcap"],
        d,
        2,
        &["text.mcap", "reading MCAP"],
        &["writing"],
    );

    // Reading a flight log (ULog): the file and what is wrong with it; replaying one: the
    // parameters it lacks.
    write("text.ulg", "not a log");
    says(
        &["params", "text.ulg"],
        d,
        2,
        &["reading text.ulg", "not a ULog file"],
        &[],
    );
    says(
        &["replay", "text.ulg"],
        d,
        2,
        &["reading text.ulg", "not a ULog file"],
        &[],
    );

    // Arguments: the flag and what would be right.
    says(
        &["run", "short.toml", "--scene-hz", "0"],
        d,
        2,
        &["--scene-hz", "positive number of Hz"],
        &[],
    );
    says(
        &["run", "short.toml", "--log-every", "10"],
        d,
        2,
        &["--log-every: no longer exists", "--truth-hz HZ"],
        &[],
    );
    says(
        &["run", "short.toml", "--truth-hz=-1"],
        d,
        2,
        &["--truth-hz", "positive number of Hz"],
        &[],
    );
    says(
        &["replay", "text.ulg", "--fresh-ms=-3"],
        d,
        2,
        &["--fresh-ms", "milliseconds >= 0"],
        &[],
    );
    says(
        &["run", "short.toml", "--controller", "nope"],
        d,
        2,
        &["short", "--controller", "nope"],
        &[],
    );

    // A campaign: its file and the field.
    write(
        "c.toml",
        "name = \"c\"\nscenario = \"short.toml\"\nseeds = 0\n",
    );
    says(
        &["campaign", "c.toml"],
        d,
        2,
        &["c.toml", "seeds", ">= 1"],
        &[],
    );
}

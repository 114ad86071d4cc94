//! Print a few signals of one run over time (development aid):
//! `cargo run --release -p quad-sim --example probe -- SCENARIO.toml LABEL`
use quad_sim::{Scenario, run_selected};
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let s = Scenario::load(&args[1])?;
    let runs = run_selected(&s, &[args[2].as_str()])?;
    let r = &runs[0].record;
    for k in (0..r.len()).step_by(250) {
        let e = r.euler_at(k);
        println!(
            "t {:6.2} att_err {:7.3} deg euler ({:7.2} {:7.2} {:7.2}) pos {:?} sp {:?} thrust {:?} u {:?}",
            r.t[k],
            r.att_err[k].to_degrees(),
            e[0].to_degrees(),
            e[1].to_degrees(),
            e[2].to_degrees(),
            r.position.get(k).map(|p| [
                (p[0] * 1e3).round() / 1e3,
                (p[1] * 1e3).round() / 1e3,
                (p[2] * 1e3).round() / 1e3
            ]),
            r.position_sp.get(k),
            r.thrust_sp.get(k),
            r.command[k].map(|x| (x * 1e3).round() / 1e3)
        );
    }
    Ok(())
}

#![allow(missing_docs, clippy::unwrap_used)]
fn main() {
    for name in std::env::args().skip(1) {
        let s = quad_sim::Scenario::load(&name).unwrap();
        for r in quad_sim::loops::analyze_selected(&s, &[]).unwrap() {
            println!(
                "== {} {:?} stable={} coupled={}",
                r.label, r.kind, r.stable, r.coupled
            );
            for a in &r.axes {
                if let Some(rl) = &a.rate {
                    println!(
                        "  {} rate {:?} olu={}",
                        a.axis, rl.margins, rl.open_loop_unstable_poles
                    );
                }
                println!(
                    "  {} att  {:?} olu={}",
                    a.axis, a.attitude.margins, a.attitude.open_loop_unstable_poles
                );
                for p in a.dominant_poles(4) {
                    println!(
                        "     pole {:.4} {:+.4}j wn {:.3} z {:.3}",
                        p.s.re, p.s.im, p.natural_frequency_rad_s, p.damping
                    );
                }
            }
        }
    }
}

//! Renders the paper's Figures 2-5 from a default run (PPC) and its PD baseline.
//!
//! `cargo run --release -p sim-host --example figures [-- OUT_DIR]` (default `tmp-figs`).

use std::error::Error;
use std::path::PathBuf;

use sim_host::closed_loop::{fly, InProcess};
use sim_host::plots::{write_figures, Series};
use sim_host::scenario::Scenario;

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("tmp-figs"), PathBuf::from);
    let ppc = Scenario::default();
    let mut pd = ppc.clone();
    pd.controller.law = controller::LawKind::Pd;
    let run = |sc: &Scenario| -> Result<_, Box<dyn Error>> {
        let mut ep =
            InProcess(controller::Controller::new(sc.controller).map_err(|e| e.to_string())?);
        Ok(fly(sc, &mut ep, |_, _| {})?)
    };
    let (a, b) = (run(&ppc)?, run(&pd)?);
    let f = ppc.controller.funnel;
    let paths = write_figures(
        &dir,
        &Series {
            label: "PPC",
            rows: &a.rows,
        },
        Some(&Series {
            label: "PD",
            rows: &b.rows,
        }),
        (f.kappa_lo, f.kappa_hi),
    )?;
    for p in paths {
        println!("{}", p.display());
    }
    Ok(())
}

//! PNG figures reproducing the paper's Figures 2-5 from closed-loop traces.
//!
//! Drawn with `plotters`' bitmap backend into an RGB buffer and encoded with `png`: no
//! system library and no installed font is needed, the text is rendered by `ab_glyph`
//! from DejaVu Sans embedded in the binary (the `dejavu` crate) and registered at run
//! time.
//!
//! Units in the figures: angles in degrees, positions in m (errors in mm), forces in N,
//! torques in N m, time in s since capture. The primary run is drawn solid red, the
//! secondary one dashed blue, references dashed black.
//!
//! Rooms: the data of the runs and the entry points here; [`panels`] (a panel, its range
//! and legend), [`render`] (drawing and PNG encoding), [`paper`] (the paper's figures),
//! [`contact`] (the unknown-jack contact figure), [`grasp`] (the grasp loads), [`navigation`]
//! (the estimate against the truth, when the flight sensor suite flies). The campaign's figures
//! (`campaign::figures`) use the same rendering.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use rayon::prelude::*;

use sim_core::trace::TraceRow;

mod contact;
mod grasp;
mod navigation;
mod panels;
mod paper;
mod render;

pub use contact::write_contact_figure;
use panels::*;
use paper::*;
use render::*;
pub(crate) use render::{font, render, Area};

/// Width of every figure (px).
pub const WIDTH: u32 = 1600;
/// Height of every figure (px).
pub const HEIGHT: u32 = 1000;
/// The files written by [`write_figures`], in order.
pub const FILES: [&str; 5] = [
    "fig2_task.png",
    "fig3_joints.png",
    "fig4_force_torques.png",
    "fig5_errors.png",
    "fig6_grasp.png",
];

/// Written beside [`FILES`] when the run flew the flight sensor suite (its rows carry the
/// navigation's telemetry).
pub const NAV_FILE: &str = "fig7_navigation.png";

/// The family name the embedded font is registered under.
const FONT: &str = "sans-serif";
/// Lines per panel beyond which a line is decimated (min/max per bucket, so spikes stay).
const MAX_POINTS: usize = 3000;
/// Share of samples left out at each end of a clipped (percentile) y range.
const CLIP_TAIL: f64 = 0.005;

const PRIMARY: RGBColor = RGBColor(215, 25, 28);
const SECONDARY: RGBColor = RGBColor(30, 90, 200);
const REFERENCE: RGBColor = RGBColor(0, 0, 0);
/// Per-joint colours (primary warm, secondary cool) for panels holding three joints.
const PRIMARY_JOINTS: [RGBColor; 3] = [
    RGBColor(215, 25, 28),
    RGBColor(240, 140, 0),
    RGBColor(150, 30, 140),
];
const SECONDARY_JOINTS: [RGBColor; 3] = [
    RGBColor(30, 90, 200),
    RGBColor(0, 160, 160),
    RGBColor(40, 150, 40),
];

/// One run to draw.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// Legend label (e.g. "PPC").
    pub label: &'a str,
    /// The run's trace.
    pub rows: &'a [TraceRow],
}

/// Why the figures could not be written.
#[derive(Debug)]
pub enum PlotError {
    /// The embedded font could not be registered.
    Font,
    /// The output directory or a file could not be created or written.
    Io(PathBuf, std::io::Error),
    /// Drawing failed.
    Draw(String),
    /// PNG encoding failed.
    Encode(PathBuf, String),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Font => write!(f, "plots: the embedded font could not be registered"),
            PlotError::Io(p, e) => write!(f, "plots: {}: {e}", p.display()),
            PlotError::Draw(m) => write!(f, "plots: drawing failed: {m}"),
            PlotError::Encode(p, m) => write!(f, "plots: {}: PNG encoding: {m}", p.display()),
        }
    }
}
impl std::error::Error for PlotError {}

pub(crate) fn draw_err<E: fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// One figure of [`write_figures`].
#[derive(Clone, Copy, Debug)]
enum Figure {
    Task,
    Joints,
    ForceTorques,
    Errors,
    Grasp,
    Navigation,
}

impl Figure {
    /// The title drawn above the figure.
    fn title(self) -> &'static str {
        match self {
            Figure::Task => "Fig. 2  Task space: carrier attitude and plug pose vs planned trajectory Xd (angles in deg)",
            Figure::Joints => "Fig. 3  Joint angles of the left (θ1-θ3) and right (θ4-θ6) arms",
            Figure::ForceTorques => "Fig. 4  Contact force and joint torques",
            Figure::Errors => "Fig. 5  Tracking errors |e| = |X - Xc| (log scale) against the prescribed funnel, motors enabled",
            Figure::Grasp => "Fig. 6  Grasp loads: internal force and moment, each gripper's load against its rating",
            Figure::Navigation => "Fig. 7  Navigation: the estimate against the plant's truth (flight sensor suite)",
        }
    }

    fn draw(
        self,
        a: &Area,
        runs: &Runs,
        kappa: ([f64; 4], [f64; 4]),
        rating: (f64, f64),
    ) -> Result<(), PlotError> {
        match self {
            Figure::Task => fig2(a, runs),
            Figure::Joints => fig3(a, runs),
            Figure::ForceTorques => fig4(a, runs),
            Figure::Errors => fig5(a, runs, kappa),
            Figure::Grasp => grasp::fig6(a, runs, rating),
            Figure::Navigation => navigation::fig7(a, runs),
        }
    }
}

/// Writes fig2_task.png, fig3_joints.png, fig4_force_torques.png, fig5_errors.png and
/// fig6_grasp.png (and [`NAV_FILE`] when the primary run flew the flight sensor suite)
/// into `dir` (created if missing) and returns their paths. `kappa` =
/// (kappa_lo, kappa_hi) funnel bound factors per component; `rating` the grippers' force
/// and moment rating (N, N m).
///
/// The figures are independent: they are drawn and encoded in parallel (rayon's pool),
/// each into its own file; every one is attempted, and the first error in file order is
/// the one returned.
pub fn write_figures(
    dir: &Path,
    primary: &Series,
    secondary: Option<&Series>,
    kappa: ([f64; 4], [f64; 4]),
    rating: (f64, f64),
) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| PlotError::Io(dir.to_path_buf(), e))?;
    let runs = Runs::new(primary, secondary);
    let mut jobs: Vec<(Figure, PathBuf)> = [
        Figure::Task,
        Figure::Joints,
        Figure::ForceTorques,
        Figure::Errors,
        Figure::Grasp,
    ]
    .into_iter()
    .zip(FILES.iter().map(|f| dir.join(f)))
    .collect();
    if navigation::flown(primary.rows) {
        jobs.push((Figure::Navigation, dir.join(NAV_FILE)));
    }
    let drawn: Vec<Result<(), PlotError>> = jobs
        .par_iter()
        .map(|(figure, path)| {
            render(path, figure.title(), |a| {
                figure.draw(a, &runs, kappa, rating)
            })
        })
        .collect();
    drawn.into_iter().collect::<Result<(), PlotError>>()?;
    Ok(jobs.into_iter().map(|(_, path)| path).collect())
}

/// Registers DejaVu Sans (regular and bold) once per process.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

// ---------------------------------------------------------------------------------------
// Data

/// The runs, with the time span shared by every panel.
struct Runs<'a> {
    primary: Series<'a>,
    secondary: Option<Series<'a>>,
    t_end: f64,
}

impl<'a> Runs<'a> {
    fn new(primary: &Series<'a>, secondary: Option<&Series<'a>>) -> Self {
        let t_end = std::iter::once(primary)
            .chain(secondary)
            .flat_map(|s| s.rows.iter().map(|r| r.t))
            .filter(|t| t.is_finite())
            .fold(0.0_f64, f64::max);
        Self {
            primary: *primary,
            secondary: secondary.copied(),
            t_end: if t_end > 0.0 { t_end } else { 25.0 },
        }
    }

    /// The runs with their role (primary first).
    fn each(&self) -> impl Iterator<Item = (Role, &Series<'a>)> {
        std::iter::once((Role::Primary, &self.primary))
            .chain(self.secondary.iter().map(|s| (Role::Secondary, s)))
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Role {
    Primary,
    Secondary,
}

impl Role {
    fn color(self) -> RGBColor {
        match self {
            Role::Primary => PRIMARY,
            Role::Secondary => SECONDARY,
        }
    }
    fn joint_color(self, j: usize) -> RGBColor {
        match self {
            Role::Primary => PRIMARY_JOINTS[j % 3],
            Role::Secondary => SECONDARY_JOINTS[j % 3],
        }
    }
    fn dash(self) -> Dash {
        match self {
            Role::Primary => Dash::Solid,
            Role::Secondary => Dash::Dashed,
        }
    }
}

/// `(t, f(row))` for every row.
fn column(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.t, f(r))).collect()
}

/// Time of the first row with the motors enabled.
fn enable_time(rows: &[TraceRow]) -> Option<f64> {
    rows.iter().find(|r| r.enabled()).map(|r| r.t)
}

/// Task component `i` in display units: degrees for angles, metres for positions.
fn task_scale(i: usize) -> f64 {
    if i == 0 || i == 3 {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    }
}

/// Task error component `i` in display units: degrees for angles, millimetres otherwise.
fn error_scale(i: usize) -> (f64, &'static str) {
    if i == 0 || i == 3 {
        (180.0 / std::f64::consts::PI, "deg")
    } else {
        (1e3, "mm")
    }
}

const TASK_NAMES: [&str; 4] = [
    "carrier attitude θ0",
    "plug position xBt",
    "plug position yBt",
    "plug attitude θBt",
];
const TASK_SYMBOLS: [&str; 4] = ["θ0", "xBt", "yBt", "θBt"];
/// Settling time after enable from which the magnified error panels fit their y range.
const SETTLE: f64 = 2.0;
const TASK_UNITS: [&str; 4] = ["deg", "m", "m", "deg"];

/// Colours of overlaid runs (one per jack in a contact figure, one per worst run in a
/// campaign's trajectories), cycled.
pub(crate) const RUN_COLORS: [RGBColor; 6] = [
    RGBColor(215, 25, 28),
    RGBColor(240, 140, 0),
    RGBColor(40, 150, 40),
    RGBColor(30, 90, 200),
    RGBColor(150, 30, 140),
    RGBColor(0, 160, 160),
];

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn synthetic(n: usize, phase: f64) -> Vec<TraceRow> {
        (0..n)
            .map(|k| {
                let t = k as f64 * 0.01;
                let s = (t + phase).sin();
                let mu = 0.49 * (-5.0 * (t - 1.5).max(0.0)).exp() + 0.01;
                TraceRow {
                    t,
                    q: [0.1 * s; 9],
                    qd: [0.0; 9],
                    qt: [0.0; 3],
                    x: [0.01 * s, 0.5 + 0.01 * s, 0.2, 0.02 * s],
                    xd: [0.01 * s + 1e-5, 0.5 + 0.01 * s + 1e-4, 0.2, 0.02 * s],
                    xc: [0.0; 4],
                    e: [
                        1e-3 * s * mu,
                        1e-4 * s,
                        2e-4,
                        if k == 7 { f64::NAN } else { 1e-5 },
                    ],
                    s: [0.0; 4],
                    mu,
                    fe: 5.0 * s,
                    fd: 5.0,
                    tau: [if k == 160 { 500.0 } else { 10.0 * s }; 7],
                    stage: 1,
                    faults: 0,
                    w_norm: 0.0,
                    funnel_margin: 1.0,
                    saturation: 1.0,
                    mode: u8::from(t >= 1.5),
                    contact: Default::default(),
                    grasp: sim_core::plant::GraspLoads {
                        left: [20.0 * s, 10.0, 5.0 * s],
                        right: [-20.0 * s, 12.0, -5.0 * s],
                        net: [0.0, 22.0, 0.0],
                        internal: [20.0 * s, -1.0, 5.0 * s],
                    },
                    clipped: 0,
                    nav: None,
                }
            })
            .collect()
    }

    fn unique_dir(tag: &str) -> PathBuf {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        std::env::temp_dir().join(format!(
            "sim-host-plots-{tag}-{}-{nanos}",
            std::process::id()
        ))
    }

    /// Decodes an RGB PNG written by `write_png`, checking the signature and IHDR first.
    fn check_png(path: &Path) -> Vec<u8> {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (WIDTH, HEIGHT));
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        buf
    }

    fn ink(rgb: &[u8], y0: u32, y1: u32) -> usize {
        rgb[(y0 * WIDTH * 3) as usize..(y1 * WIDTH * 3) as usize]
            .chunks(3)
            .filter(|p| p.iter().any(|c| *c < 200))
            .count()
    }

    /// The figures of `a` (PPC) and `b` (PD) overlaid, into `dir`.
    fn ppc_and_pd(dir: &Path, a: &[TraceRow], b: &[TraceRow]) -> Vec<PathBuf> {
        write_figures(
            dir,
            &Series {
                label: "PPC",
                rows: a,
            },
            Some(&Series {
                label: "PD",
                rows: b,
            }),
            ([1.0; 4], [1.0, 1.0, 1.0, 0.5]),
            (30.0, 8.0),
        )
        .unwrap()
    }

    #[test]
    fn writes_five_non_blank_pngs() {
        let a = synthetic(2000, 0.0);
        let b = synthetic(2000, 0.7);
        let dir = unique_dir("full");
        let paths = ppc_and_pd(&dir, &a, &b);
        assert_eq!(
            paths.len(),
            FILES.len(),
            "no navigation figure without the suite"
        );
        for (p, name) in paths.iter().zip(FILES) {
            assert!(p.ends_with(name));
            let rgb = check_png(p);
            // The title band holds only text: ink there means the embedded font renders.
            let title = ink(&rgb, 0, 40);
            assert!(title > 800, "{name}: title band has {title} dark pixels");
            let body = ink(&rgb, 44, HEIGHT);
            assert!(body > 50_000, "{name}: body has {body} dark pixels");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_navigation_figure_is_drawn_when_the_suite_flies() {
        let nav = controller::Controller::<f64>::new(controller::Config::paper())
            .unwrap()
            .navigation();
        let with_nav = |rows: Vec<TraceRow>| -> Vec<TraceRow> {
            rows.into_iter()
                .enumerate()
                .map(|(k, mut r)| {
                    let mut estimate = nav;
                    estimate.attitude[0] = r.q[2] + 1e-5 * (k as f64 * 0.01).sin();
                    estimate.attitude_std[0] = 2e-5;
                    estimate.gyro_bias = 1e-5;
                    for j in 0..6 {
                        estimate.joints[j] = r.q[3 + j] + 3e-6 * (j as f64 + 1.0);
                    }
                    let mut x = r.x;
                    x[1] += 2e-4;
                    r.nav = Some(sim_core::trace::NavRow {
                        estimate,
                        x,
                        gyro_bias: 1.2e-5,
                        offsets: [0.0; 6],
                        cm_velocity: [0.0; 2],
                    });
                    r
                })
                .collect()
        };
        let a = with_nav(synthetic(2000, 0.0));
        let b = with_nav(synthetic(2000, 0.7));
        let dir = unique_dir("nav");
        let paths = ppc_and_pd(&dir, &a, &b);
        assert_eq!(paths.len(), FILES.len() + 1);
        let last = paths.last().unwrap();
        assert!(last.ends_with(NAV_FILE));
        let rgb = check_png(last);
        let body = ink(&rgb, 44, HEIGHT);
        assert!(body > 20_000, "{NAV_FILE}: body has {body} dark pixels");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_and_single_runs_do_not_fail() {
        let dir = unique_dir("empty");
        let paths = write_figures(
            &dir,
            &Series {
                label: "PPC",
                rows: &[],
            },
            None,
            ([1.0; 4], [1.0; 4]),
            (f64::INFINITY, f64::INFINITY),
        )
        .unwrap();
        for p in &paths {
            check_png(p);
        }
        let one = synthetic(1, 0.0);
        let paths = write_figures(
            &dir,
            &Series {
                label: "PPC",
                rows: &one,
            },
            None,
            ([1.0; 4], [1.0; 4]),
            (f64::INFINITY, f64::INFINITY),
        )
        .unwrap();
        assert_eq!(paths.len(), FILES.len());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn clipped_range_excludes_spikes() {
        let mut pts: Vec<(f64, f64)> = (0..1000).map(|k| (k as f64, (k as f64).sin())).collect();
        pts[500].1 = 900.0;
        let p = Panel::new("t", "y", (0.0, 1000.0))
            .scale(Scale::Clipped)
            .line(Line::new("a", PRIMARY, Dash::Solid, pts));
        let ((lo, hi), clipped) = y_range(&p);
        assert!(hi < 10.0 && lo > -10.0, "{lo} {hi}");
        assert!(clipped.unwrap().contains("900"));
    }
}

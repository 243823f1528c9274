//! `carina fit-study <clouds…>`: fit every surface model to each trachea cloud, time the fits,
//! find the (time, RMSE) Pareto front, write `fit_study.csv` and `fit_study.svg`, and print the
//! chosen model with the reason.
//!
//! Clouds are `.pcd` or `.ply` files (or folders of them) expressed in the trachea frame (x along
//! the airway, z up out of the lumen): the fit is `z = P(x, y)`. Coordinates are metres unless
//! `--scale` says otherwise (`--scale 0.001` for millimetre files such as Zivid exports).

use anyhow::{Context, Result, bail};
use carina_core::Frame;
use carina_core::io::{ReadOptions, read_cloud_set};
use carina_surface::{Robust, StudyOptions, SurfaceModel, fit_study_named};
use std::path::PathBuf;

/// Robust-fit choice on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RobustArg {
    /// Ordinary least squares.
    None,
    /// Huber IRLS.
    Huber,
    /// Tukey biweight IRLS (rejects gross outliers).
    Tukey,
}

/// Arguments of `carina fit-study`.
#[derive(Debug, clap::Args)]
pub struct FitStudyArgs {
    /// Trachea point clouds (.pcd / .ply), or folders holding them.
    #[arg(required = true)]
    pub clouds: Vec<PathBuf>,
    /// Output folder (gets fit_study.csv and fit_study.svg).
    #[arg(long, default_value = "sim_results/fit_study")]
    pub out: PathBuf,
    /// Fits per (cloud, model); the median time is reported.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Models to compare, comma-separated (e.g. poly11,poly55,poly1010); default: poly11 … poly1010.
    #[arg(long, value_delimiter = ',')]
    pub models: Vec<String>,
    /// Factor from file units to metres (0.001 for files in millimetres).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Outlier-resistant fitting for every fit.
    #[arg(long, value_enum, default_value_t = RobustArg::None)]
    pub robust: RobustArg,
    /// The choice takes the fastest front model within this fraction of the best mean RMSE.
    #[arg(long, default_value_t = 0.05)]
    pub rmse_tolerance: f64,
}

/// Runs the study (progress on stderr, results in `args.out`, the choice on stdout).
pub fn run(args: &FitStudyArgs) -> Result<()> {
    let models: Vec<SurfaceModel> = if args.models.is_empty() {
        SurfaceModel::all()
    } else {
        args.models
            .iter()
            .map(|m| SurfaceModel::parse(m))
            .collect::<Result<_, _>>()
            .context("--models")?
    };
    let opts = ReadOptions {
        scale: args.scale,
        frame: Frame::Trachea,
    };
    let clouds = read_cloud_set(&args.clouds, &opts)?;
    for (name, c) in &clouds {
        eprintln!("read {name} ({} valid points)", c.valid_count());
    }
    let study = StudyOptions {
        repeats: args.repeats,
        robust: match args.robust {
            RobustArg::None => None,
            RobustArg::Huber => Some(Robust::huber()),
            RobustArg::Tukey => Some(Robust::tukey()),
        },
        rmse_tolerance: args.rmse_tolerance,
    };
    eprintln!(
        "fitting {} models x {} clouds x {} repeats (one thread)…",
        models.len(),
        clouds.len(),
        args.repeats
    );
    let named: Vec<(String, &carina_core::PointCloud)> =
        clouds.iter().map(|(n, c)| (n.clone(), c)).collect();
    let r = fit_study_named(&named, &models, &study)?;
    for row in r.rows.iter().filter(|row| row.error.is_some()) {
        eprintln!(
            "warning: {} {}: {}",
            row.cloud,
            row.model,
            row.error.as_deref().unwrap_or("")
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create folder", args.out.display()))?;
    let csv = args.out.join("fit_study.csv");
    let svg = args.out.join("fit_study.svg");
    r.write_csv(&csv)?;
    r.write_svg(&svg)?;
    eprintln!("wrote {} and {}", csv.display(), svg.display());
    println!("Pareto front (mean over {} clouds):", clouds.len());
    println!(
        "  {:>9} {:>6} {:>12} {:>10}",
        "model", "coefs", "fit time ms", "RMSE mm"
    );
    for &i in &r.front {
        let m = &r.models[i];
        println!(
            "  {:>9} {:>6} {:>12.3} {:>10.4}",
            m.model.name(),
            m.n_coefficients,
            m.mean_fit_time_s * 1e3,
            m.mean_rmse_m * 1e3
        );
    }
    match &r.choice {
        Some(c) => println!("chosen model: {}\nreason: {}", c.model, c.reason),
        None => bail!(
            "no model fitted every cloud; see the errors in {}",
            csv.display()
        ),
    }
    Ok(())
}

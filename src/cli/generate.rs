//! `springnet generate`.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use springnet::generate::{Fix, Shape, Spec};
use springnet::plural::count;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct GenerateArgs {
    #[command(subcommand)]
    shape: ShapeArgs,
    /// Output folder.
    #[arg(long, global = true, default_value = "generated")]
    out: PathBuf,
    /// Node spacing in m.
    #[arg(long, global = true, default_value_t = 0.1)]
    spacing: f64,
    /// Stiffness of every spring in N.
    #[arg(long, global = true, default_value_t = 1000.0)]
    stiffness: f64,
    /// Total mass in kg, shared equally [default: 1 kg per node].
    #[arg(long, global = true)]
    mass: Option<f64>,
    /// Time step of the scenario written, in s.
    #[arg(long, global = true, default_value_t = 0.01)]
    dt: f64,
    /// End time of the scenario written, in s.
    #[arg(long = "t-end", global = true, default_value_t = 1.0)]
    t_end: f64,
    /// Overwrite nodes.txt, springs.txt or scenario.toml in OUT that springnet did not
    /// write.
    #[arg(long, global = true)]
    force: bool,
}

#[derive(Subcommand, Debug)]
enum ShapeArgs {
    /// A 2D sheet: structural springs, optional shear and bending springs.
    Sheet {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
        /// Both diagonals of every cell.
        #[arg(long)]
        shear: bool,
        /// Skip-one (bending) springs along x and y.
        #[arg(long)]
        bend: bool,
        /// Fixed side: top, left, corners or none.
        #[arg(long, default_value = "top")]
        fix: Fix,
    },
    /// A 3D cloth in the horizontal plane, pinned at two corners, falling under gravity.
    Cloth {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
    },
    /// A 3D cubic lattice with face diagonals, its bottom layer fixed.
    Lattice {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
        /// Nodes along z (≥ 2).
        #[arg(long)]
        nz: usize,
    },
}

pub fn execute(args: &GenerateArgs) -> Result<ExitCode> {
    let start = std::time::Instant::now();
    springnet::interrupt::enter(springnet::interrupt::Phase::Generating);
    let shape = match args.shape {
        ShapeArgs::Sheet {
            nx,
            ny,
            shear,
            bend,
            fix,
        } => Shape::Sheet {
            nx,
            ny,
            shear,
            bend,
            fix,
        },
        ShapeArgs::Cloth { nx, ny } => Shape::Cloth { nx, ny },
        ShapeArgs::Lattice { nx, ny, nz } => Shape::Lattice { n: [nx, ny, nz] },
    };
    let spec = Spec {
        shape,
        spacing: args.spacing,
        stiffness: args.stiffness,
        total_mass: args.mass,
        dt: args.dt,
        t_end: args.t_end,
    };
    let (label, generated) = spec.generate()?;
    generated
        .write(&args.out, &label, spec.dt, spec.t_end, args.force)
        .with_context(|| format!("cannot write into `{}`", args.out.display()))?;
    println!(
        "springnet: wrote {label} ({}D, {}, {}, {} fixed) into {} in {:.2} s",
        generated.dim,
        count(generated.positions.len() / generated.dim, "node"),
        count(generated.springs.len(), "spring"),
        generated.fixed.len(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

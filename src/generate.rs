//! Generated networks for tests and benchmarks.

use crate::network::{default_gravity, Network, NetworkError};

/// A 2D square sheet of `nx × ny` nodes with spacing `spacing` (m), structural springs
/// (horizontal and vertical) and both shear diagonals, all of stiffness `stiffness` (N),
/// 1 kg per node, hanging from its fixed top row under default gravity.
pub fn hanging_sheet(
    nx: usize,
    ny: usize,
    spacing: f64,
    stiffness: f64,
) -> Result<Network, NetworkError> {
    let id = |ix: usize, iy: usize| iy * nx + ix;
    let mut positions = Vec::with_capacity(2 * nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            positions.push(ix as f64 * spacing);
            positions.push(-(iy as f64) * spacing);
        }
    }
    let mut springs = Vec::new();
    for iy in 0..ny {
        for ix in 0..nx {
            if ix + 1 < nx {
                springs.push((id(ix, iy), id(ix + 1, iy), stiffness));
            }
            if iy + 1 < ny {
                springs.push((id(ix, iy), id(ix, iy + 1), stiffness));
            }
            if ix + 1 < nx && iy + 1 < ny {
                springs.push((id(ix, iy), id(ix + 1, iy + 1), stiffness));
                springs.push((id(ix + 1, iy), id(ix, iy + 1), stiffness));
            }
        }
    }
    let fixed: Vec<usize> = (0..nx).collect();
    Network::new(
        2,
        positions,
        &springs,
        vec![1.0; nx * ny],
        &fixed,
        default_gravity(2),
    )
}

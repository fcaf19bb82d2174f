//! A pair potential tabulated on a uniform Cartesian grid in h, bilinear interpolation.

use crate::error::{Result, VertexGasError, check_positive};
use forcespace_cell::Vec2;

/// `V(h)` on the nodes `x_i = x0 + i dx` (`i < nx`), `y_j = y0 + j dy` (`j < ny`), stored
/// row-major as `values[i * ny + j] = V(x_i, y_j)` (a numpy `(nx, ny)` array, first index x).
///
/// Interpolation: bilinear inside the node rectangle `[x0, x_{nx−1}] × [y0, y_{ny−1}]`; **zero
/// outside it** (the table's support). The grid must be symmetric about the origin
/// (`x0 = −x_{nx−1}`, `y0 = −y_{ny−1}`) and the values symmetric under `h → −h`, since a pair's
/// energy may not depend on the order of the pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
}

impl Table {
    /// Builds and validates a table (see the type's documentation for the layout).
    pub fn new(x0: f64, dx: f64, nx: usize, y0: f64, dy: f64, ny: usize, values: Vec<f64>) -> Result<Table> {
        check_positive("dx", dx)?;
        check_positive("dy", dy)?;
        for (name, n) in [("nx", nx), ("ny", ny)] {
            if n < 2 {
                return Err(VertexGasError::CountOutOfRange { name, value: n, allowed: format!("{name} >= 2") });
            }
        }
        if values.len() != nx * ny {
            return Err(VertexGasError::Shape {
                name: "values",
                detail: format!("expected nx*ny = {} entries ({nx} x {ny}), got {}", nx * ny, values.len()),
            });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(VertexGasError::NonFinite { name: "values", index, value });
        }
        for (name, o, d, n) in [("x0", x0, dx, nx), ("y0", y0, dy, ny)] {
            let end = o + d * (n - 1) as f64;
            if !o.is_finite() || (o + end).abs() > 1e-9 * (1.0 + end.abs()) {
                return Err(VertexGasError::Asymmetric {
                    detail: format!("the grid must be centred on h = 0: {name} = {o}, last node {end}"),
                });
            }
        }
        let scale = 1.0 + values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..nx {
            for j in 0..ny {
                let a = values[i * ny + j];
                let b = values[(nx - 1 - i) * ny + (ny - 1 - j)];
                if (a - b).abs() > 1e-9 * scale {
                    return Err(VertexGasError::Asymmetric {
                        detail: format!("V[{i},{j}] = {a} but V[{},{}] = {b}", nx - 1 - i, ny - 1 - j),
                    });
                }
            }
        }
        Ok(Table { x0, y0, dx, dy, nx, ny, values })
    }

    /// `(x0, dx, y0, dy)` of the node grid.
    pub fn grid(&self) -> (f64, f64, f64, f64) {
        (self.x0, self.dx, self.y0, self.dy)
    }

    /// The largest |h| at which the table can be non-zero (its corner distance).
    pub fn extent(&self) -> f64 {
        Vec2::new(self.x0, self.y0).norm()
    }

    /// Bilinear interpolation at `h`; zero outside the node rectangle.
    #[inline]
    pub fn eval(&self, h: Vec2) -> f64 {
        let fx = (h.x - self.x0) / self.dx;
        let fy = (h.y - self.y0) / self.dy;
        let mx = (self.nx - 1) as f64;
        let my = (self.ny - 1) as f64;
        if !(fx >= 0.0 && fx <= mx && fy >= 0.0 && fy <= my) {
            return 0.0;
        }
        let i = (fx as usize).min(self.nx - 2);
        let j = (fy as usize).min(self.ny - 2);
        let u = fx - i as f64;
        let w = fy - j as f64;
        let k = i * self.ny + j;
        let v = &self.values;
        (1.0 - u) * ((1.0 - w) * v[k] + w * v[k + 1]) + u * ((1.0 - w) * v[k + self.ny] + w * v[k + self.ny + 1])
    }
}

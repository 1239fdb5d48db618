//! Featherstone spatial algebra in world coordinates (Plücker coordinates at the world origin).
//!
//! Motion vectors are (angular w, linear v), where v is the velocity of the body-fixed point
//! that currently coincides with the world origin; force vectors are (moment n about the world
//! origin, force f). The externally visible Jacobians use (linear, angular) row order instead.

use core::ops::{Add, AddAssign, Mul, Sub};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Spatial motion vector (velocity, acceleration or a column of a motion subspace S).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part.
    pub w: Vector3<f64>,
    /// Linear part: velocity of the body point at the world origin.
    pub v: Vector3<f64>,
}

/// Spatial force vector (wrench with its moment taken about the world origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment about the world origin.
    pub n: Vector3<f64>,
    /// Force.
    pub f: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Velocity of the body point `r` (world coordinates) moving with this motion.
    pub fn point_velocity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.v + self.w.cross(r)
    }

    /// Motion cross product `self x m` (Featherstone's crm).
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// Force cross product `self x* f` (Featherstone's crf).
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// Power pairing `self . f` of a motion with a force.
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }
}

impl AddAssign for Motion {
    fn add_assign(&mut self, o: Motion) {
        self.w += o.w;
        self.v += o.v;
    }
}

impl Mul<f64> for Motion {
    type Output = Motion;
    fn mul(self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }
}

impl Add for Force {
    type Output = Force;
    fn add(self, o: Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

impl AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

impl Sub for Force {
    type Output = Force;
    fn sub(self, o: Force) -> Force {
        Force {
            n: self.n - o.n,
            f: self.f - o.f,
        }
    }
}

/// Spatial inertia about the origin of the frame it is expressed in: mass `m`, first moment
/// `h = m c` (c the centre of mass) and rotational inertia `i_o` about the origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialInertia {
    /// Mass.
    pub m: f64,
    /// First moment of mass m c.
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin (not about the CoM).
    pub i_o: Matrix3<f64>,
}

/// Skew-symmetric matrix with `skew(a) b = a x b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

impl SpatialInertia {
    /// From mass, centre of mass `c` and rotational inertia `i_c` about the CoM (parallel axis
    /// theorem: `i_o = i_c + m (|c|^2 1 - c c^T)`).
    pub fn from_mass_com(m: f64, c: Vector3<f64>, i_c: Matrix3<f64>) -> Self {
        let i_o = i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        Self { m, h: c * m, i_o }
    }

    /// The same inertia expressed in frame B, given the pose `x_ba` of its frame A in B.
    pub fn transformed(&self, x_ba: &Isometry3<f64>) -> Self {
        let r = x_ba.rotation.to_rotation_matrix();
        let r = r.matrix();
        let p = x_ba.translation.vector;
        let hr = r * self.h;
        let px = skew(&p);
        let hx = skew(&hr);
        Self {
            m: self.m,
            h: hr + p * self.m,
            i_o: r * self.i_o * r.transpose() - hx * px - px * hx - px * px * self.m,
        }
    }

    /// Momentum (spatial force) `I V` of a body moving with `V`.
    pub fn apply(&self, vel: &Motion) -> Force {
        Force {
            n: self.i_o * vel.w + self.h.cross(&vel.v),
            f: vel.v * self.m - self.h.cross(&vel.w),
        }
    }

    /// Centre of mass, or the frame origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.m > 0.0 {
            self.h / self.m
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = self.com();
        self.i_o - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.m
    }
}

impl Add for SpatialInertia {
    type Output = SpatialInertia;
    fn add(self, o: SpatialInertia) -> SpatialInertia {
        SpatialInertia {
            m: self.m + o.m,
            h: self.h + o.h,
            i_o: self.i_o + o.i_o,
        }
    }
}

impl AddAssign for SpatialInertia {
    fn add_assign(&mut self, o: SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i_o += o.i_o;
    }
}

//! The model's acceleration of the independent coordinates `qc = [th0, th1, th2, th3]`
//! for the next step's rate propagation, and its error (**ours**).
//!
//! After the laws, `Mc qc'' = B tau_d - bc + jy fe` with the torques the actuators are
//! taken to deliver (`tau_d`: the commands through a first-order lag at
//! `nav.actuator_bandwidth`), solved by Cholesky (`solve::spd4`). Its error, 1 sigma per
//! coordinate: a floor (`nav.carrier_accel_noise` on the carrier, `nav.model_accel_noise`
//! on the arm) plus `nav.model_accel_fraction` of the largest `|qc''|` of the last
//! `nav.model_accel_memory` seconds (a decaying peak): a transient's torques are not
//! delivered as commanded, nor when.
//!
//! Used by the navigation on the sensor suite and by the rate tracker on the full state
//! (filter.rs). Fixed size, no loops beyond the seven torques.

use nalgebra::{Matrix4, SMatrix, Vector4};

use super::config::NavConfig;
use super::solve;
use crate::real::{c, Real};

/// The propagation's memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Propagation<T> {
    /// `qc''` of the last step's delivered torques (zero when unknown).
    pub accel: Vector4<T>,
    /// Decaying peak of `|qc''|` per coordinate.
    pub peak: [T; 4],
    decay: T,
    /// The torques the actuators are taken to deliver, and the lag's coefficient per step.
    delivered: [T; 7],
    lag: T,
}

impl<T: Real> Propagation<T> {
    /// At rest, for the tuning `cfg` and control period `dt`.
    pub fn new(cfg: &NavConfig<T>, dt: T) -> Self {
        let z = T::zero();
        Self {
            accel: Vector4::zeros(),
            peak: [z; 4],
            decay: (-dt / cfg.model_accel_memory.max(dt)).exp(),
            delivered: [z; 7],
            lag: if cfg.actuator_bandwidth > z {
                T::one() - (-c::<T>(core::f64::consts::TAU) * cfg.actuator_bandwidth * dt).exp()
            } else {
                T::one()
            },
        }
    }

    /// Coordinate `i`'s acceleration and its error (1 sigma) for this step's propagation;
    /// advances that coordinate's peak (call once per coordinate and step).
    #[inline]
    pub fn take(&mut self, i: usize, cfg: &NavConfig<T>) -> (T, T) {
        let i = i.min(3);
        let floor = if i == 0 {
            cfg.carrier_accel_noise
        } else {
            cfg.model_accel_noise
        };
        let a = self.accel[i];
        let peak = a.abs().max(self.peak[i] * self.decay);
        self.peak[i] = peak;
        (a, floor + cfg.model_accel_fraction * peak)
    }

    /// After the laws: the acceleration of the commanded `torques` (through the lag) on
    /// the step's reduced model (`Mc`, `bc`, `B`) with the contact force `fe` along the
    /// plug's Jacobian row `jy`. `false` (acceleration zero) if `Mc` is not positive
    /// definite.
    pub fn feed(
        &mut self,
        mc: &Matrix4<T>,
        bc: &Vector4<T>,
        actuation: &SMatrix<T, 4, 7>,
        jy: &Vector4<T>,
        fe: T,
        torques: &[T; 7],
    ) -> bool {
        for (d, t) in self.delivered.iter_mut().zip(torques) {
            *d += self.lag * (*t - *d);
        }
        let tau = SMatrix::<T, 7, 1>::from(self.delivered);
        match solve::spd4(mc, &(actuation * tau - bc + jy * fe)) {
            Some(a) => {
                self.accel = a;
                true
            }
            None => {
                self.accel = Vector4::zeros();
                false
            }
        }
    }

    /// A step without torques known (refused by the laws): no acceleration.
    pub fn clear(&mut self) {
        self.accel = Vector4::zeros();
    }
}

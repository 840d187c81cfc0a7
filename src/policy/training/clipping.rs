//! Clipping the gradient to a global norm over every parameter of a module.

use super::*;

pub(super) struct GlobalNorm<'a> {
    gradients: &'a GradientsParams,
    squared: f64,
}

impl ModuleVisitor for GlobalNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(gradient) = self.gradients.get::<D>(param.id) {
            self.squared += f64::from(gradient.powi_scalar(2).sum().into_scalar::<f32>());
        }
    }
}

pub(super) struct Rescale {
    gradients: GradientsParams,
    factor: f64,
}

impl ModuleVisitor for Rescale {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(gradient) = self.gradients.remove::<D>(param.id) {
            self.gradients
                .register(param.id, gradient.mul_scalar(self.factor));
        }
    }
}

/// Scales all gradients together so that their joint L2 norm is at most `max_norm` (burn's
/// `GradientClipping::Norm` clips each tensor on its own).
pub(super) fn clip_global_norm<M: Module>(
    model: &M,
    gradients: GradientsParams,
    max_norm: f64,
) -> GradientsParams {
    let mut norm = GlobalNorm {
        gradients: &gradients,
        squared: 0.0,
    };
    model.visit(&mut norm);
    let length = norm.squared.sqrt();
    if length <= max_norm || !length.is_finite() {
        return gradients;
    }
    let mut rescale = Rescale {
        gradients,
        factor: max_norm / length,
    };
    model.visit(&mut rescale);
    rescale.gradients
}

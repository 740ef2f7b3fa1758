//! Each part of one Stage 1 iteration timed alone, fused against the libtorch
//! reference, on the run's current layout (`telligram bench`).

use std::time::Instant;

use tch::{Kind, Tensor};

use super::step::update_letter;
use super::Stage1;
use crate::error::Result;
use crate::prior::schedule::{alpha_bar, annealed_t};
use crate::stage1::arrangement::letter_geoms;
use crate::stage1::losses::{morphology_terms, shape_terms};
use crate::stage1::morphology::to_vec;
use crate::stage1::objective::{Masks, ParticleObjective};
use crate::stage1::{render_fused, render_ref};

/// One part's time per call, milliseconds (`None`: that path has no own version).
#[derive(Clone, Debug)]
pub struct PartTiming {
    /// The part, in words.
    pub part: &'static str,
    /// On the fused path.
    pub fused_ms: f64,
    /// On the reference path.
    pub reference_ms: Option<f64>,
}

fn per_call(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let start = Instant::now();
    for _ in 0..reps {
        f();
    }
    start.elapsed().as_secs_f64() * 1e3 / reps.max(1) as f64
}

impl Stage1 {
    /// Times render (forward + backward), morphology (union, close, fill), the
    /// shape terms, the objective's backward pass, the prior with score
    /// distillation and the projection, `reps` calls each, on particle 0.
    /// `reference_render: false` skips the slow dense reference renderer.
    pub fn profile_parts(&mut self, reps: usize, reference_render: bool) -> Result<Vec<PartTiming>> {
        let p = self.spec.params.stage1.clone();
        let res = p.resolution;
        let n = res * res;
        let canvas = self.canvas(res);
        let geo = self.pixel_geometry(0, res);
        let letters = letter_geoms(&geo, &self.letters);
        let k = self.letters.len();
        let area0: Vec<f64> = self.state.particles[0].letters.iter().map(|l| l.area0).collect();
        let edges: Vec<Vec<[u32; 2]>> = self.letters.iter().map(|l| l.edges.clone()).collect();
        let radii: Vec<Vec<f32>> = self.letters.iter().map(|l| l.radii.clone()).collect();
        let radius = f64::from(canvas.radius);
        let reps_ref = reps.div_ceil(4).max(1);
        let mut out = Vec::new();

        // Render, forward and backward with a unit gradient.
        let mut fwd = render_fused::Render::default();
        let mut grads = Vec::new();
        let ones = vec![1.0f32; k * n];
        let fused = per_call(reps, || {
            render_fused::render_into(&canvas, &letters, &mut fwd);
            render_fused::backward_into(&canvas, &letters, &fwd, &ones, &mut grads);
        });
        let reference = reference_render.then(|| {
            per_call(reps_ref.div_ceil(4), || {
                let leaves = render_ref::joint_leaves(&geo, tch::Device::Cpu);
                render_ref::render(&leaves, &edges, &radii, res, res, radius, p.softness)
                    .sum(Kind::Float)
                    .backward();
            })
        });
        out.push(PartTiming {
            part: "render, forward + backward",
            fused_ms: fused,
            reference_ms: reference,
        });

        // Morphology and shape terms, forward.
        let alpha = fwd.alpha().to_vec();
        let a = Tensor::from_slice(&alpha).reshape([k as i64, res as i64, res as i64]);
        let mut o = ParticleObjective::default();
        let fused = per_call(reps, || {
            o.morphology(Masks::from(&fwd), (res, res), &self.band_px, &p)
        });
        let reference = per_call(reps_ref, || {
            tch::no_grad(|| morphology_terms(&a, &self.band, &p));
        });
        out.push(PartTiming {
            part: "morphology: union, close, fill",
            fused_ms: fused,
            reference_ms: Some(reference),
        });
        let m = tch::no_grad(|| morphology_terms(&a, &self.band, &p));
        let fused = per_call(reps, || o.shape_terms(Masks::from(&fwd), &p, &area0));
        let reference = per_call(reps_ref, || {
            drop(tch::no_grad(|| shape_terms(&a, &m, &p, &area0)));
        });
        out.push(PartTiming {
            part: "losses: overlap, single, area",
            fused_ms: fused,
            reference_ms: Some(reference),
        });

        // The objective's backward pass for a pixel gradient on the occupancy.
        let g_occ: Vec<f32> = (0..n).map(|i| ((i * 7919 % 101) as f32 / 101.0) - 0.5).collect();
        let mut g_alpha = Vec::new();
        let fused = per_call(reps, || {
            o.backward(Masks::from(&fwd), &self.band_px, &g_occ, &p, &mut g_alpha)
        });
        let g = Tensor::from_slice(&g_occ).reshape([res as i64, res as i64]);
        let reference = per_call(reps_ref, || {
            let leaf = a.copy().set_requires_grad(true);
            let m = morphology_terms(&leaf, &self.band, &p);
            let (ov, single, area, _) = shape_terms(&leaf, &m, &p, &area0);
            let total = (&m.occupancy * &g).sum(Kind::Float)
                + ov * p.lambda_overlap
                + single * p.lambda_single
                + area * p.lambda_area;
            total.backward();
        });
        out.push(PartTiming {
            part: "objective backward (reference: forward + autograd)",
            fused_ms: fused,
            reference_ms: Some(reference),
        });

        // The prior and score distillation: libtorch on both paths.
        let it = self.state.iteration;
        let ab = alpha_bar(annealed_t(it, p.steps, p.t_max, p.t_min));
        let occ: Vec<f32> = o.occupancy.iter().map(|v| 2.0 * v - 1.0).collect();
        let x = Tensor::from_slice(&occ).reshape([1, 1, res as i64, res as i64]);
        let eps = super::evaluate::noise(self.state.seed, it, 1, res);
        let mut failed = None;
        let prior = per_call(reps, || match self.distil(&x, &eps, ab, it) {
            Ok(d) => drop(to_vec(&d.grad)),
            Err(e) => failed = Some(e),
        });
        if let Some(e) = failed {
            return Err(e);
        }
        out.push(PartTiming {
            part: "prior + score distillation (libtorch)",
            fused_ms: prior,
            reference_ms: None,
        });

        // The projection and update of every letter (plain Rust on both paths).
        let force: Vec<Vec<kurbo::Vec2>> = grads
            .iter()
            .map(|g| {
                g.iter()
                    .map(|v| kurbo::Vec2::new(-f64::from(v[0]), -f64::from(v[1])))
                    .collect()
            })
            .collect();
        let saved = self.state.clone();
        let update = per_call(reps, || {
            let (iteration, base_scale) = (self.state.iteration, self.state.base_scale);
            let letters = &mut self.state.particles[0].letters;
            for ((st, l), f) in self.letters.iter().zip(letters.iter_mut()).zip(&force) {
                update_letter(&self.spec.params.stage1, st, l, iteration, base_scale, f);
            }
        });
        self.state = saved;
        out.push(PartTiming {
            part: "projection + update (Rust)",
            fused_ms: update,
            reference_ms: None,
        });
        Ok(out)
    }
}

//! The refinement of a case: its regions, stencil and pass, for kernel `K`.

use crate::case::{to_vector, BodyConfig, Case, PatternName, RefinementConfig, RegionConfig, StencilConfig};
use crate::CaseError;
use sph_core::{Real, Vector};
use sph_kernels::Kernel;
use sph_refine::optimise::level_stencil;
use sph_refine::region::Distance;
use sph_refine::{
    Band, BoxRegion, NoRefinement, Pattern, Refinement, RefinementParams, Refiner, Region, Stencil,
};
use std::sync::Arc;

/// The pattern of a case's name for it.
pub fn pattern(p: PatternName) -> Pattern {
    match p {
        PatternName::Hexagon => Pattern::Hexagon,
        PatternName::Square => Pattern::Square,
        PatternName::Icosahedron => Pattern::Icosahedron,
        PatternName::KitsionasWhitworth => Pattern::KitsionasWhitworth,
    }
}

/// The stencil a case's refinement uses with kernel `K`.
pub fn stencil<const D: usize, K: Kernel<D>>(case: &Case, r: &RefinementConfig, kernel: K) -> Stencil {
    let p = pattern(r.pattern);
    match r.stencil {
        StencilConfig::Level => level_stencil::<D, K>(kernel, p, case.h_over_dp).0,
        StencilConfig::Given { eps, alpha, lambda_centre } => match lambda_centre {
            Some(l) => Stencil { pattern: p, eps, alpha, lambda_centre: l },
            None => Stencil::equal_masses(p, eps, alpha),
        },
    }
}

/// The regions of a case's refinement. Bands need a 2D body outline.
pub(crate) fn regions<const D: usize>(
    case: &Case,
    r: &RefinementConfig,
) -> Result<Vec<Box<dyn Region<D>>>, CaseError> {
    let mut out: Vec<Box<dyn Region<D>>> = Vec::new();
    for (k, region) in r.regions.iter().enumerate() {
        match region {
            RegionConfig::Box { min, max, level } => out.push(Box::new(BoxRegion {
                min: to_vector::<D>(min),
                max: to_vector::<D>(max),
                level: *level,
            })),
            RegionConfig::Band { body, width, level } => {
                let field = format!("refinement.regions[{k}].body");
                if D != 2 {
                    // Every 3D body (a Box as a Cuboid) is a solid with a distance.
                    let config = &case.geometry.bodies[*body];
                    let solid: Arc<dyn sph_geometry::Shape3> = Arc::from(
                        config.solid().map_err(|e| CaseError::invalid(field.clone(), body, e.to_string()))?,
                    );
                    let (lo, hi) = solid.bounds();
                    let (w, name) = (*width, format!("geometry.bodies[{body}] ({})", solid.label()));
                    // The solid's box grown by the width first: a hull's distance is an iteration.
                    let distance: Distance<D> = Arc::new(move |x: &Vector<D>| {
                        let p = Vector::<3>::from_fn(|k, _| x[k]);
                        if (0..3).any(|k| p[k] < lo[k] - w || p[k] > hi[k] + w) {
                            Real::INFINITY
                        } else {
                            solid.signed_distance(&p)
                        }
                    });
                    out.push(Box::new(Band { distance, width: w, level: *level, name }));
                    continue;
                }
                let shape = case.geometry.bodies[*body]
                    .shape()
                    .map_err(|e| CaseError::invalid(field.clone(), body, e.to_string()))?;
                let (lo, hi) = shape.bounds();
                let w = *width;
                let shape: Arc<dyn sph_geometry::Shape2> = Arc::from(shape);
                // The outline's box grown by the width first: most particles are far away, and
                // a polygon's distance costs a pass over its segments.
                let distance: Distance<D> = Arc::new(move |x: &Vector<D>| {
                    let p = sph_core::Vector::<2>::new(x[0], x[1]);
                    if p.x < lo.x - w || p.x > hi.x + w || p.y < lo.y - w || p.y > hi.y + w {
                        Real::INFINITY
                    } else {
                        shape.signed_distance(&p)
                    }
                });
                out.push(Box::new(Band {
                    distance,
                    width: w,
                    level: *level,
                    name: shape_label(case, *body),
                }));
            }
        }
    }
    Ok(out)
}

fn shape_label(case: &Case, body: usize) -> String {
    format!(
        "geometry.bodies[{body}] ({})",
        case.geometry.bodies[body].shape().map(|s| s.label()).unwrap_or_default()
    )
}

/// The refiner of a case: [`NoRefinement`] without the field.
pub fn refiner<const D: usize, K: Kernel<D>>(
    case: &Case,
    kernel: K,
) -> Result<Box<dyn Refiner<D>>, CaseError> {
    let Some(r) = &case.refinement else {
        return Ok(Box::new(NoRefinement));
    };
    let params = RefinementParams {
        stencil: stencil::<D, K>(case, r, kernel),
        dp: case.dp,
        h: case.h(),
        every: r.every,
        merge: r.merge,
    };
    let refinement = Refinement::new(kernel, params, regions::<D>(case, r)?)
        .map_err(|e| CaseError::invalid("refinement", "-", e.to_string()))?;
    Ok(Box::new(refinement))
}

/// The level of each body's wall particles: the finest level of the regions that hold the
/// whole body (a band around it, or a box around its bounds), 0 without refinement. The fluid
/// beside a body in a band is of the band's level, and a wall of coarse particles beside it
/// would be sampled at a spacing the fluid does not have (a fine particle between two coarse
/// wall particles sees a dent).
pub fn body_wall_levels(case: &Case) -> Vec<u8> {
    let bodies = &case.geometry.bodies;
    let Some(r) = &case.refinement else {
        return vec![0; bodies.len()];
    };
    (0..bodies.len())
        .map(|b| {
            let bounds = body_bounds(&bodies[b]);
            r.regions
                .iter()
                .filter(|region| match region {
                    RegionConfig::Band { body, .. } => *body == b,
                    RegionConfig::Box { min, max, .. } => bounds.as_ref().is_some_and(|(lo, hi)| {
                        (0..lo.len().min(min.len())).all(|k| min[k] <= lo[k] && hi[k] <= max[k])
                    }),
                })
                .map(|region| match region {
                    RegionConfig::Band { level, .. } | RegionConfig::Box { level, .. } => *level,
                })
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// A body's bounding box (min, max), m: a 3D solid's or a 2D outline's; None where the body
/// cannot be made (the case validation has refused it first).
pub(crate) fn body_bounds(body: &BodyConfig) -> Option<(Vec<Real>, Vec<Real>)> {
    if body.is_solid() {
        body.solid().ok().map(|s| {
            let (lo, hi) = s.bounds();
            (lo.iter().copied().collect(), hi.iter().copied().collect())
        })
    } else {
        body.shape().ok().map(|s| {
            let (lo, hi) = s.bounds();
            (vec![lo.x, lo.y], vec![hi.x, hi.y])
        })
    }
}

/// The ratio of the spacings of two successive levels of a case's refinement (1 without).
pub fn level_ratio(case: &Case) -> Real {
    case.refinement.as_ref().map_or(1.0, |r| pattern(r.pattern).level_ratio())
}

/// The layers of a body's walls at spacing `s`: as many as keep the wall as thick as the
/// case's layers of dp, so coarse fluid that reaches a refined body still has a full support
/// of wall behind its surface.
pub fn body_wall_layers(case: &Case, s: Real) -> usize {
    (case.wall_layers() as Real * case.dp / s - 1e-9).ceil() as usize
}

/// The particle spacing of each body's walls, m: dp over the level ratio to the power of its
/// wall level ([`body_wall_levels`]).
pub fn body_wall_spacings(case: &Case) -> Vec<Real> {
    let ratio = level_ratio(case);
    body_wall_levels(case).into_iter().map(|l| case.dp / ratio.powi(l as i32)).collect()
}

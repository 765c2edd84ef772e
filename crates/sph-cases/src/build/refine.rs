//! The refinement of a case: its regions, stencil and pass, for kernel `K`.

use crate::case::{to_vector, Case, PatternName, RefinementConfig, RegionConfig, StencilConfig};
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
fn regions<const D: usize>(case: &Case, r: &RefinementConfig) -> Result<Vec<Box<dyn Region<D>>>, CaseError> {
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
                    return Err(CaseError::invalid(
                        field,
                        body,
                        "a band needs a 2D body outline; use a Box in 3D",
                    ));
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

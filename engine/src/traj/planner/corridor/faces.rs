//! A polytope's faces, for drawing it (the playground, the MCAP scene): its vertices are the
//! feasible intersections of three planes, and each plane's vertices, ordered around their
//! centre, bound its face.

use super::Polytope;
use crate::math::{Real, Vec3};

/// How far outside a plane an intersection may lie and still count as a vertex, m.
const TOL: Real = 1e-9;

impl Polytope {
    /// Its faces: for each plane that bounds it, the face's vertices in order around it
    /// (empty planes left out).
    pub fn faces(&self) -> Vec<Vec<[Real; 3]>> {
        let m = self.a.len();
        let n: Vec<Vec3> = self.a.iter().map(|a| Vec3::from(*a)).collect();
        // Vertices with the planes they lie on.
        let mut vertices: Vec<(Vec3, Vec<usize>)> = Vec::new();
        for i in 0..m {
            for j in i + 1..m {
                for k in j + 1..m {
                    let det = n[i].dot(&n[j].cross(&n[k]));
                    if det.abs() < 1e-12 {
                        continue;
                    }
                    let x =
                        (n[j].cross(&n[k]) * self.b[i] + n[k].cross(&n[i]) * self.b[j] + n[i].cross(&n[j]) * self.b[k])
                            / det;
                    if self.violation([x.x, x.y, x.z]) > TOL {
                        continue;
                    }
                    match vertices.iter_mut().find(|(v, _)| (v - x).norm() < 1e-7) {
                        Some((_, planes)) => planes.extend([i, j, k]),
                        None => vertices.push((x, vec![i, j, k])),
                    }
                }
            }
        }
        let mut faces = Vec::new();
        for (p, normal) in n.iter().enumerate() {
            let on: Vec<Vec3> = vertices.iter().filter(|(_, planes)| planes.contains(&p)).map(|(v, _)| *v).collect();
            if on.len() < 3 {
                continue;
            }
            let c = on.iter().fold(Vec3::zeros(), |s, v| s + v) / on.len() as Real;
            let u = (on[0] - c).normalize();
            let w = normal.cross(&u);
            let mut around: Vec<(Real, Vec3)> =
                on.iter().map(|v| (libm::atan2((v - c).dot(&w), (v - c).dot(&u)), *v)).collect();
            around.sort_by(|a, b| a.0.total_cmp(&b.0));
            faces.push(around.into_iter().map(|(_, v)| [v.x, v.y, v.z]).collect());
        }
        faces
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube has six square faces of four corners each, all its corners.
    #[test]
    fn a_cube_has_six_square_faces() {
        let mut cube = Polytope { a: Vec::new(), b: Vec::new() };
        for e in [Vec3::x(), Vec3::y(), Vec3::z()] {
            cube.push(e, 1.0);
            cube.push(-e, 0.0);
        }
        let faces = cube.faces();
        assert_eq!(faces.len(), 6);
        for f in &faces {
            assert_eq!(f.len(), 4);
            // Consecutive corners are one edge (1 m) apart: ordered around the face.
            for k in 0..4 {
                let (a, b) = (Vec3::from(f[k]), Vec3::from(f[(k + 1) % 4]));
                assert!(((a - b).norm() - 1.0).abs() < 1e-12, "{f:?}");
            }
        }
    }
}

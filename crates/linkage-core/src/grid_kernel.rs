//! The workspace grid's inner loop: a fixed-width, branch-free batch of poses along one row (`phi1` fixed)
//! so that the compiler can vectorise it. Every formula here is the one of `closure.rs` / `ik.rs`,
//! rewritten over lanes; `tests/core/workspace.rs` checks it pose by pose against [`Linkage::analyze`].
//!
//! What the grid lets us precompute: per column, `Rz(phi2) p` and `Rz(phi2) u0` of each chain (only a
//! rotation about `y` by `phi1` remains per pose); per chain, the crank's and the crank housing's split
//! along and across the servo axis. The servo angle itself is never needed: its cosine and sine follow
//! from `t = tan(alpha / 2) = num / den` as `(den^2 - num^2, 2 num den) / (den^2 + num^2)`.

use crate::geometry::Linkage;

/// Poses per batch.
pub(crate) const LANES: usize = 8;

type Lanes = [f64; LANES];

/// Per-chain constants of the kernel.
#[derive(Debug, Clone, Copy)]
struct ChainConsts {
    /// `s + r_par` (the crank circle's centre).
    centre: [f64; 3],
    /// `2 (n x r)` and `2 r_perp`: `e1 = d . (2 n x r)`, `e2 = d . (2 r_perp)`.
    two_nxr: [f64; 3],
    two_rperp: [f64; 3],
    /// `r_perp`, `n x r`: the crank's turning part, `q - s - r_par = ca r_perp + sa n x r`.
    r_perp: [f64; 3],
    nxr: [f64; 3],
    /// `|r_perp|^2 - l^2`.
    e3_offset: f64,
    /// Square-root sign of the physical branch.
    branch: f64,
    /// Crank housing at `alpha = 0`, split along / across the axis, and `n x` it.
    h_par: [f64; 3],
    h_perp: [f64; 3],
    h_nx: [f64; 3],
    /// `1 / l`: `|w| = l` on the IK solution, so `w . h / l` is the joint angle's cosine.
    inv_l: f64,
}

/// Per-column data of one chain, structure of arrays padded to a whole number of batches.
#[derive(Debug, Clone, Default)]
struct ChainColumns {
    /// `Rz(phi2) p`.
    p: [Vec<f64>; 3],
    /// `Rz(phi2) u0` (foot housing before the `phi1` rotation).
    u: [Vec<f64>; 3],
}

/// Everything precomputed for one linkage on one set of `phi2` columns.
#[derive(Debug, Clone)]
pub(crate) struct RowKernel {
    chains: [ChainConsts; 2],
    columns: [ChainColumns; 2],
    n_columns: usize,
    cos_limit: f64,
}

/// Outputs of one batch.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Batch {
    pub real: [bool; LANES],
    pub valid: [bool; LANES],
    /// `+inf` where `Jx` is singular.
    pub lambda: Lanes,
    /// `lambda` of the mirrored pose `(-phi1, phi2)` of a z-mirror-symmetric linkage (only when asked for,
    /// else unset): `|J^T (-1, 1)| / sqrt 2` at this pose, from the same `J`.
    pub lambda_mirror: Lanes,
    pub min_joint_cos: Lanes,
    /// `acos(min_joint_cos)`, the largest joint angle (only when asked for, else unset).
    pub max_joint_angle: Lanes,
    pub det_jx: Lanes,
    pub det_jq: Lanes,
}

fn arr(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl RowKernel {
    pub(crate) fn new(linkage: &Linkage, phi2: &[f64], cos_limit: f64) -> Self {
        let padded = phi2.len().div_ceil(LANES) * LANES;
        let chains = std::array::from_fn(|k| {
            // The chain's own split of the crank (the scalar IK's), so both solve the same numbers.
            let c = &linkage.chains()[k];
            let s = c.spec();
            let n = s.n;
            let h = linkage.crank_housing_at_zero[k];
            let h_par = n * n.dot(&h);
            ChainConsts {
                centre: arr(&c.circle_centre),
                two_nxr: arr(&(2.0 * c.n_cross_r)),
                two_rperp: arr(&(2.0 * c.r_perp)),
                r_perp: arr(&c.r_perp),
                nxr: arr(&c.n_cross_r),
                e3_offset: c.e3_offset,
                branch: linkage.branch[k],
                h_par: arr(&h_par),
                h_perp: arr(&(h - h_par)),
                h_nx: arr(&n.cross(&h)),
                inv_l: 1.0 / s.l,
            }
        });
        let columns = std::array::from_fn(|k| {
            let p = linkage.chains()[k].spec().p;
            let u = linkage.neutral_rod[k];
            let mut cols = ChainColumns::default();
            for comp in 0..3 {
                cols.p[comp] = Vec::with_capacity(padded);
                cols.u[comp] = Vec::with_capacity(padded);
            }
            for j in 0..padded {
                // Padding repeats the last column; its lanes are never reported.
                let (s2, c2) = phi2[j.min(phi2.len() - 1)].sin_cos();
                let rz = |v: &nalgebra::Vector3<f64>| [c2 * v.x - s2 * v.y, s2 * v.x + c2 * v.y, v.z];
                let (rp, ru) = (rz(&p), rz(&u));
                for comp in 0..3 {
                    cols.p[comp].push(rp[comp]);
                    cols.u[comp].push(ru[comp]);
                }
            }
            cols
        });
        Self { chains, columns, n_columns: phi2.len(), cos_limit }
    }

    /// Number of batches per row.
    #[inline(always)]
    pub(crate) fn batches(&self) -> usize {
        self.n_columns.div_ceil(LANES)
    }

    /// Number of real columns in batch `b` (the last one may be partial).
    #[inline(always)]
    pub(crate) fn lanes_in(&self, b: usize) -> usize {
        (self.n_columns - b * LANES).min(LANES)
    }

    /// One chain's IK, rod and joint cosines over the lanes of a batch.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn chain_lanes(
        &self,
        k: usize,
        c1: f64,
        s1: f64,
        base: usize,
        real: &mut [bool; LANES],
        min_cos: &mut Lanes,
        w: &mut [Lanes; 3],
        rp: &mut [Lanes; 3],
        jq: &mut Lanes,
    ) {
        let ch = &self.chains[k];
        let cols = &self.columns[k];
        // Fixed-size views: one bounds check per batch, so the lane loop can vectorise.
        let (cpx, cpy, cpz) = (lanes(&cols.p[0], base), lanes(&cols.p[1], base), lanes(&cols.p[2], base));
        let (cux, cuy, cuz) = (lanes(&cols.u[0], base), lanes(&cols.u[1], base), lanes(&cols.u[2], base));
        for lane in 0..LANES {
            let (px, py, pz) = (cpx[lane], cpy[lane], cpz[lane]);
            // R p = Ry(phi1) Rz(phi2) p.
            let r = [c1 * px + s1 * pz, py, -s1 * px + c1 * pz];
            let d = [ch.centre[0] - r[0], ch.centre[1] - r[1], ch.centre[2] - r[2]];
            let e1 = dot(&d, &ch.two_nxr);
            let e2 = dot(&d, &ch.two_rperp);
            let e3 = dot(&d, &d) + ch.e3_offset;
            let disc = e1 * e1 + (e2 - e3) * (e2 + e3);
            let sq = disc.max(0.0).sqrt();
            let (num, den) = crate::ik::tan_half_fraction([e1, e2, e3], ch.branch, sq);
            let inv = 1.0 / (den * den + num * num);
            let (ca, sa) = ((den * den - num * num) * inv, 2.0 * num * den * inv);
            real[lane] &= disc >= 0.0 && inv.is_finite();
            // w = q - R p = (s + r_par + ca r_perp + sa n x r) - R p = d + ca r_perp + sa n x r.
            let wv = [
                d[0] + ca * ch.r_perp[0] + sa * ch.nxr[0],
                d[1] + ca * ch.r_perp[1] + sa * ch.nxr[1],
                d[2] + ca * ch.r_perp[2] + sa * ch.nxr[2],
            ];
            // Crank housing Rot(n, alpha) h0 and foot housing R u0; |w| = l on the IK solution.
            let hc = [
                ch.h_par[0] + ca * ch.h_perp[0] + sa * ch.h_nx[0],
                ch.h_par[1] + ca * ch.h_perp[1] + sa * ch.h_nx[1],
                ch.h_par[2] + ca * ch.h_perp[2] + sa * ch.h_nx[2],
            ];
            let (ux, uy, uz) = (cux[lane], cuy[lane], cuz[lane]);
            let hf = [c1 * ux + s1 * uz, uy, -s1 * ux + c1 * uz];
            let cos_c = dot(&wv, &hc);
            let cos_f = dot(&wv, &hf);
            min_cos[lane] = min_cos[lane].min(cos_c.min(cos_f) * ch.inv_l);
            for comp in 0..3 {
                w[comp][lane] = wv[comp];
                rp[comp][lane] = r[comp];
            }
            // Jq's entry d|w|^2 / d alpha = 2 w . (n x (q - s)): |w|^2 - l^2 = e1 sin(alpha) + e2 cos(alpha) + e3
            // (the IK's own equation), so its derivative is e1 cos(alpha) - e2 sin(alpha).
            jq[lane] = e1 * ca - e2 * sa;
        }
    }

    /// Evaluate batch `b` of the row with `phi1` given by its cosine and sine; with `mirror`, also
    /// [`Batch::lambda_mirror`], with `angles` [`Batch::max_joint_angle`]. Both flags are constants where
    /// the callers are compiled (the kernel is inlined), so the lane loop has no branch on them.
    #[inline(always)]
    pub(crate) fn batch(&self, c1: f64, s1: f64, b: usize, mirror: bool, angles: bool) -> Batch {
        let base = b * LANES;
        let mut real = [true; LANES];
        let mut min_cos: Lanes = [1.0; LANES];
        // Per chain: w (rod), R p and the chain's Jq entry: what the Jacobians need.
        let mut w = [[[0.0; LANES]; 3]; 2];
        let mut rp = [[[0.0; LANES]; 3]; 2];
        let mut jq = [[0.0; LANES]; 2];
        // The two chains as straight-line code, so that their independent square roots and divisions overlap.
        let [w0, w1] = &mut w;
        let [rp0, rp1] = &mut rp;
        let [jq0, jq1] = &mut jq;
        self.chain_lanes(0, c1, s1, base, &mut real, &mut min_cos, w0, rp0, jq0);
        self.chain_lanes(1, c1, s1, base, &mut real, &mut min_cos, w1, rp1, jq1);
        let mut out = Batch { real, ..Batch::default() };
        for lane in 0..LANES {
            // Rows of Jx: eq1 = chain of alpha2 (k = 1), eq2 = chain of alpha1 (k = 0).
            let row = |k: usize| {
                let (wx, wy, wz) = (w[k][0][lane], w[k][1][lane], w[k][2][lane]);
                let (rx, ry, rz) = (rp[k][0][lane], rp[k][1][lane], rp[k][2][lane]);
                // -2 w . (y x Rp) and -2 w . ((s1, 0, c1) x Rp).
                let d1 = -2.0 * (wx * rz - wz * rx);
                let d2 = -2.0 * (-wx * c1 * ry + wy * (c1 * rx - s1 * rz) + wz * s1 * ry);
                (d1, d2, jq[k][lane])
            };
            let (a, b, g2) = row(1);
            let (c, d, g1) = row(0);
            let det = a * d - b * c;
            let norm_sq = a * a + b * b + c * c + d * d;
            let singular = !(det.abs() > crate::closure::SINGULAR_RELATIVE_DET * norm_sq);
            // lambda = |J^T u| / sqrt 2, J^T u = -Jq^T Jx^-T u, for u = (1, 1); at the mirrored pose
            // J' = diag(-1, 1) J S (S swaps the servos), so lambda' is the same with u = (-1, 1). One
            // division for both: the divider is the kernel's narrowest unit.
            let scale = std::f64::consts::FRAC_1_SQRT_2 / det.abs();
            let lambda_of = |t1: f64, t2: f64| (t1 * t1 + t2 * t2).sqrt() * scale;
            let is_real = out.real[lane];
            let defined = |lambda: f64| if !is_real { f64::NAN } else if singular { f64::INFINITY } else { lambda };
            out.lambda[lane] = defined(lambda_of(g1 * (a - b), g2 * (d - c)));
            if mirror {
                out.lambda_mirror[lane] = defined(lambda_of(g1 * (a + b), g2 * (c + d)));
            }
            out.det_jx[lane] = if is_real { det } else { f64::NAN };
            out.det_jq[lane] = if is_real { -g1 * g2 } else { f64::NAN };
            out.min_joint_cos[lane] = if is_real { min_cos[lane].clamp(-1.0, 1.0) } else { f64::NAN };
            if angles {
                out.max_joint_angle[lane] = crate::trig::acos::<crate::trig::Plain>(out.min_joint_cos[lane]);
            }
            out.valid[lane] = is_real && min_cos[lane] >= self.cos_limit;
        }
        out
    }
}

#[inline(always)]
fn lanes(v: &[f64], base: usize) -> &Lanes {
    v[base..base + LANES].try_into().expect("columns are padded to whole batches")
}

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

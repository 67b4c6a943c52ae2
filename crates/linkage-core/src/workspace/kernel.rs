//! The workspace grid's inner loop: a fixed-width, branch-free batch of poses along one row (`phi1` fixed)
//! so that the compiler can vectorise it. Every pose formula is the one of `pose.rs` / `ik.rs`, called per
//! lane on the kernel's own frame's numbers (the IK's coefficients, discriminant and root, the rod, the joints'
//! products, `Jx`'s rows, `Jq`'s entry, `det Jx` and its singularity test, `lambda`'s numerator); what is the
//! kernel's own is its frame, its precomputed row and column constants and its homogeneous bookkeeping.
//! `tests/core/workspace.rs` checks it pose by pose against [`Linkage::analyze`].
//!
//! The kernel's frame is the foot's, turned so that the second axis is `z` (see `RowKernel::new`): there a
//! foot point is `G o + Rz(q2) G (p - o)` (`G` the fixed turn taking the joint frame's `axis2` to `z`, `o` the
//! offset), and a base vector `v` is `G Ry(q1)^T v`. What the grid lets us precompute: per column,
//! `Rz(q2) G (p - o)` and `Rz(q2) G u0` of each chain; per row, the base's vectors turned ([`RowFrame`]).
//! Working in the foot's frame leaves no rotation per pose, and because `Rz(q2)` keeps `z`, every `z`
//! component a pose needs is a row constant. Per chain, the crank and the crank housing are split along and across the servo axis. The
//! servo angle itself is never needed: its cosine and sine follow from `t = tan(alpha / 2) = num / den` as
//! `(den^2 - num^2, 2 num den) / (den^2 + num^2)`.
//!
//! A linear chain runs through the same stage two as a crank whose radius is zero and whose rod is its length
//! (see [`ChainAngles`]); stage one is each kind's own. Linkages of cranks run a copy of the kernel without the
//! linear chain's terms (`LINEAR = false`), so that they pay nothing for them.

use crate::model::geometry::{arr, Actuator, Linkage};
use crate::pose::{crank_housing_dot, dot, homogeneous_det, jx_row_half, lambda_numerator_sq, turned, HousingSplit};
use crate::simd::MulAdd;
use crate::workspace::Axis;

/// Poses per batch.
pub(crate) const LANES: usize = 8;

/// Batches per chunk: how far the kernel's first stage runs ahead of the second (see [`RowKernel::servo_angles`]);
/// sinks that write maps run chunks of half of it (see `rows::eval_row_portable`).
pub(crate) const CHUNK: usize = 8;

type Lanes = [f64; LANES];

/// Per-chain constants of the kernel, in the base frame.
#[derive(Debug, Clone, Copy)]
struct ChainConsts {
    /// `s + r_par` (the crank circle's centre).
    centre: [f64; 3],
    /// `r_perp`, `n x r`: the crank's turning part, `q - s - r_par = ca r_perp + sa n x r`.
    r_perp: [f64; 3],
    nxr: [f64; 3],
    /// `|r_perp|^2 - l^2`.
    e3_offset: f64,
    /// Square-root sign of the physical branch.
    branch: f64,
    /// Crank housing at `alpha = 0`, split along / across the axis (a linear chain's: all along).
    housing: HousingSplit,
    /// `z` of `G (p - o)` and of the foot housing `G u0` (kept by `Rz(q2)`), and of the foot joint itself.
    p_z: f64,
    u_z: f64,
    x_z: f64,
    /// `1 / l` of a crank: `|w| = l` on the IK solution, so `w . h / l` is the joint angle's cosine.
    inv_l: f64,
    /// A joint is within its limit where `w . h >= cos(limit) |w|` (`cos = -inf` for a free joint). `cos(limit)
    /// |w|` of the crank-side and the foot-side joint is `a + b L` and the length factor `p + q L` (`L` the
    /// chain's length): `[crank a, crank b, foot a, foot b, p, q]`, a crank's `[cos l, 0, cos l, 0, 1, 0]` and a
    /// linear chain's `[0, cos, 0, cos, 0, 1]`. The kernel's copy for crank linkages reads the `a`s alone.
    by_length: [f64; 6],
    /// The servo's travel as `(cos, sin)` of its centre and the cosine of its half-width (`ServoArc`); for a
    /// linear chain `[1, 0, 0]`, which reads stage one's stroke margin (see [`ChainAngles`]).
    servo_arc: [f64; 3],
    /// A linear chain: its actuator-side joint is the base (`centre`, with `r_perp`, `nxr`, `e3_offset`, the
    /// housing's `h_perp` and `h_nx` zero), its value the length; `stroke` is its `[centre, half-width^2]`.
    linear: bool,
    stroke: [f64; 2],
    /// The chain's `lambda_scale` (1 for a crank).
    lambda_scale: f64,
}

/// One chain's constants for one row, in the foot's frame (each base vector `v` turned to `Ry(phi1)^T v`).
/// With `d = centre - Rz(phi2) p` (the vector from the foot joint to the crank circle's centre), its `z`
/// is a row constant, and so are the products of it that the shared formulas take innermost (they leave
/// the lane loops).
#[derive(Debug, Clone, Copy)]
struct ChainFrame {
    /// `x`, `y` of the turned centre.
    centre_xy: [f64; 2],
    d_z: f64,
    /// `2 n x r` and `2 r_perp` turned: `e1 = d . (2 n x r)`, `e2 = d . (2 r_perp)`.
    two_nxr: [f64; 3],
    two_rperp: [f64; 3],
    r_perp: [f64; 3],
    nxr: [f64; 3],
    /// The crank housing's split, turned.
    housing: HousingSplit,
}

/// Both chains' [`ChainFrame`] for one row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowFrame {
    chains: [ChainFrame; 2],
}

/// Per-column data of one chain in one batch: `x`, `y` of `Rz(phi2) p` and of `Rz(phi2) u0` (foot housing);
/// their `z` is the chain's own.
#[derive(Debug, Clone, Copy)]
struct ChainColumns {
    p: [Lanes; 2],
    u: [Lanes; 2],
}

/// Everything precomputed for one linkage on one set of `phi2` columns.
#[derive(Debug, Clone)]
pub(crate) struct RowKernel {
    chains: [ChainConsts; 2],
    /// `G` as the cosine and sine of the joint axes' angle `b`: `G v = (v_x, sin b v_y - cos b v_z,
    /// cos b v_y + sin b v_z)`; the identity for perpendicular axes.
    axes_cos_sin: [f64; 2],
    /// `G o`, the offset in the kernel's frame.
    offset: [f64; 3],
    /// `(y, z)` of `G y`, the first axis in the kernel's frame (its `x` is zero).
    first_axis: [f64; 2],
    /// Per batch of columns, both chains' [`ChainColumns`]: one allocation, in the order the rows read them.
    columns: Vec<[ChainColumns; 2]>,
    n_columns: usize,
}

/// One chain's servo angle over the lanes of a batch, as cosine and sine, and its `Jq` entry, each times
/// `norm` (homogeneous: `cos(alpha) = c / norm`); `norm` is NaN where the chain cannot close, which stage two's
/// test of the norms reads as not real. A linear chain has `norm = 1`, `s = 0`, its `Jq` entry `g = -2 L`
/// (so its length is `-g / 2`), and in `c` its stroke margin `half^2 - (L - centre)^2`, which the
/// servo-travel test (`c >= 0`, by its `servo_arc`) reads; its zero `r_perp`, `nxr`, `h_perp` and `h_nx`
/// take `c` out of the rod and the housing. Stage two keeps the rod and the Jacobians in the same form:
/// the factors cancel in `lambda` and in the joint-limit tests, so only the maps (and the optimiser's joint
/// cosines) divide them out, by one division for both chains; the summary needs none for them.
#[derive(Debug, Clone, Copy, Default)]
struct ChainAngles {
    c: Lanes,
    s: Lanes,
    g: Lanes,
    norm: Lanes,
}

/// What stage two takes from one chain in one lane (see [`RowKernel::chain_row`]).
#[derive(Debug, Clone, Copy)]
struct ChainRow {
    jx: [f64; 2],
    jq: f64,
    norm: f64,
    within: bool,
    /// The servo angle is within its travel.
    servo_within: bool,
    /// The smaller cosine of the chain's two joint angles, times `norm` and `len_factor`.
    cos_n: f64,
    /// A linear chain's length, 1 for a crank.
    len_factor: f64,
}

/// Stage one's results for a chunk of `N` batches: per batch, each chain's angles. Made once per evaluation
/// (`rows::RowScratch`) and reused by every chunk of every row.
///
/// Aligned to a page: where it fell within one, left to the stack's randomised start, changed the kernel's
/// speed (probably 4K aliasing: stores to it that match, modulo 4096, the loads around them, which the CPU
/// then holds back).
#[derive(Debug, Clone)]
#[repr(align(4096))]
pub(crate) struct ChunkAngles<const N: usize> {
    chains: [[ChainAngles; N]; 2],
}

impl<const N: usize> Default for ChunkAngles<N> {
    fn default() -> Self {
        Self { chains: [[ChainAngles::default(); N]; 2] }
    }
}

/// Outputs of one batch.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(crate) struct Batch {
    /// `+inf` where `Jx` is singular.
    pub lambda: Lanes,
    /// `lambda` of the mirrored pose `(-phi1, phi2)` of a z-mirror-symmetric linkage (only when asked for,
    /// else unset): `|J^T (-1, 1)| / sqrt 2` at this pose, from the same `J`.
    pub lambda_mirror: Lanes,
    pub min_joint_cos: Lanes,
    /// `acos(min_joint_cos)`, the largest joint angle: unset here, filled by the maps' row loop.
    pub max_joint_angle: Lanes,
    pub det_jx: Lanes,
    pub det_jq: Lanes,
    pub real: [bool; LANES],
    /// Real, every joint within its limit, both servos within their travel, and `Jx` not singular.
    pub valid: [bool; LANES],
    /// Real, with a servo angle outside its travel.
    pub beyond_servo: [bool; LANES],
    /// Real and within the limits but `Jx` singular: not valid.
    pub singular: [bool; LANES],
}

impl Batch {
    /// `lambda` at the batch's poses, or with `MIRRORED` at the mirrored poses ([`Batch::lambda_mirror`]).
    #[inline(always)]
    pub fn lambda_at<const MIRRORED: bool>(&self) -> &Lanes {
        if MIRRORED {
            &self.lambda_mirror
        } else {
            &self.lambda
        }
    }
}

/// The `z` parts of a chain's foot joint in the kernel's frame (see [`ChainConsts`]).
struct ChainFoot {
    p_z: f64,
    u_z: f64,
    x_z: f64,
}

impl RowKernel {
    /// The kernel of `linkage` on the columns `phi2`, with `joint_limit` (radians) for the joints whose
    /// travel the design does not set.
    pub(crate) fn new(linkage: &Linkage, phi2: &Axis, joint_limit: f64) -> Self {
        let joint = linkage.joint();
        let [cos_b, sin_b] = [joint.axis2.y, joint.axis2.z];
        let turn_g = |v: &nalgebra::Vector3<f64>| {
            nalgebra::Vector3::new(v.x, sin_b * v.y - cos_b * v.z, cos_b * v.y + sin_b * v.z)
        };
        let offset = turn_g(&joint.offset);
        let cos_limits = linkage.joint_limits(joint_limit).map(|lim| {
            if lim.is_finite() {
                crate::joint_limit_bound(lim).cos()
            } else {
                f64::NEG_INFINITY
            }
        });
        let feet = [0, 1].map(|k| {
            (turn_g(&(linkage.chains()[k].foot_point() - joint.offset)), turn_g(&linkage.foot_housing[k].neutral()))
        });
        let chains = std::array::from_fn(|k| {
            let h = linkage.crank_housing_at_zero[k];
            let foot = ChainFoot { p_z: feet[k].0.z, u_z: feet[k].1.z, x_z: feet[k].0.z + offset.z };
            let limits = [cos_limits[2 * k], cos_limits[2 * k + 1]];
            match &linkage.chains()[k].actuator {
                Actuator::Crank(c) => {
                    // The chain's own split of the crank (the scalar IK's), so both solve the same numbers.
                    let a = linkage.servo_arc[k];
                    ChainConsts {
                        centre: arr(&c.circle_centre),
                        r_perp: arr(&c.r_perp),
                        nxr: arr(&c.n_cross_r),
                        e3_offset: c.e3_offset,
                        branch: linkage.branch[k],
                        housing: HousingSplit::new(&c.n, &c.r_perp, &h),
                        p_z: foot.p_z,
                        u_z: foot.u_z,
                        x_z: foot.x_z,
                        inv_l: 1.0 / c.l,
                        by_length: [limits[0] * c.l, 0.0, limits[1] * c.l, 0.0, 1.0, 0.0],
                        servo_arc: [a.cos_centre, a.sin_centre, a.cos_half],
                        linear: false,
                        stroke: [0.0; 2],
                        lambda_scale: linkage.lambda_scale[k],
                    }
                }
                Actuator::Linear(c) => {
                    let [lo, hi] = c.stroke;
                    let half = 0.5 * (hi - lo) + crate::model::geometry::STROKE_TOLERANCE * hi;
                    ChainConsts {
                        centre: arr(&c.base),
                        r_perp: [0.0; 3],
                        nxr: [0.0; 3],
                        e3_offset: 0.0,
                        branch: 1.0,
                        housing: HousingSplit { par: arr(&h), perp: [0.0; 3], nx: [0.0; 3], crank_offset: 0.0 },
                        p_z: foot.p_z,
                        u_z: foot.u_z,
                        x_z: foot.x_z,
                        inv_l: 1.0,
                        by_length: [0.0, limits[0], 0.0, limits[1], 0.0, 1.0],
                        servo_arc: [1.0, 0.0, 0.0],
                        linear: true,
                        stroke: [0.5 * (lo + hi), half * half],
                        lambda_scale: linkage.lambda_scale[k],
                    }
                }
            }
        });
        let columns = column_tables(&feet.map(|(p, u)| (arr(&p), arr(&u))), phi2);
        Self {
            chains,
            axes_cos_sin: [cos_b, sin_b],
            offset: arr(&offset),
            first_axis: [sin_b, cos_b],
            columns,
            n_columns: phi2.len,
        }
    }

    /// The row constants of `phi1`.
    pub(crate) fn row_frame(&self, phi1: f64) -> RowFrame {
        let (s1, c1) = crate::simd::trig::sin_cos(phi1);
        // Written out for the two chains: `array::from_fn` made copies here.
        RowFrame { chains: [self.chain_frame(0, c1, s1), self.chain_frame(1, c1, s1)] }
    }

    /// Chain `k`'s [`ChainFrame`] for the row whose `phi1` has cosine `c1` and sine `s1`.
    #[inline(always)]
    fn chain_frame(&self, k: usize, c1: f64, s1: f64) -> ChainFrame {
        // G Ry(q1)^T v: the foot joint is Ry(q1) G^T x for x in the kernel's frame, so x . (G Ry(q1)^T v) is
        // its dot product with v.
        let [cos_b, sin_b] = self.axes_cos_sin;
        let turn = |v: &[f64; 3]| {
            let t = [c1 * v[0] - s1 * v[2], v[1], s1 * v[0] + c1 * v[2]];
            [t[0], sin_b * t[1] - cos_b * t[2], cos_b * t[1] + sin_b * t[2]]
        };
        let ch = &self.chains[k];
        let o = &self.offset;
        let turned = turn(&ch.centre);
        // d = centre - (G o + Rz(q2) G (p - o)): the offset goes with the centre.
        let centre = [turned[0] - o[0], turned[1] - o[1], turned[2] - o[2]];
        let (r_perp, nxr) = (turn(&ch.r_perp), turn(&ch.nxr));
        let (two_nxr, two_rperp) = (nxr.map(|x| 2.0 * x), r_perp.map(|x| 2.0 * x));
        let d_z = centre[2] - ch.p_z;
        let h = &ch.housing;
        ChainFrame {
            centre_xy: [centre[0], centre[1]],
            d_z,
            two_nxr,
            two_rperp,
            r_perp,
            nxr,
            housing: HousingSplit { par: turn(&h.par), perp: turn(&h.perp), nx: turn(&h.nx), ..*h },
        }
    }

    /// Whether a chain is linear: the kernel's copy with `LINEAR` is then the one to run (the copy without it
    /// leaves the linear chain's selects out, so that crank linkages run the crank code alone).
    pub(crate) fn any_linear(&self) -> bool {
        self.chains.iter().any(|c| c.linear)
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

    /// Stage one of a batch, for one chain: the IK, as the cosine and sine of the servo angle, and the
    /// chain's `Jq` entry; `norm` is NaN in the lanes where the chain cannot close.
    #[inline(always)]
    fn chain_angles<M: MulAdd, const LINEAR: bool>(
        &self,
        k: usize,
        frame: &ChainFrame,
        batch: usize,
        out: &mut ChainAngles,
    ) {
        let (ch, f) = (&self.chains[k], frame);
        let [cpx, cpy] = &self.columns[batch][k].p;
        if LINEAR && ch.linear {
            // The length L = |d| (d from the foot joint to the base), Jq = -2 L, the stroke margin in `c`.
            let mut len = [0.0; LANES];
            for (lane, len) in len.iter_mut().enumerate() {
                *len = crate::ik::linear_length::<M>([f.centre_xy[0] - cpx[lane], f.centre_xy[1] - cpy[lane], f.d_z]);
            }
            let [centre, half_sq] = ch.stroke;
            for (lane, &l) in len.iter().enumerate() {
                out.norm[lane] = if l > 0.0 { 1.0 } else { f64::NAN };
                out.g[lane] = -2.0 * l;
                out.c[lane] = M::madd(-(l - centre), l - centre, half_sq);
                out.s[lane] = 0.0;
            }
            return;
        }
        let (mut e, mut disc) = ([[0.0; LANES]; 3], [0.0; LANES]);
        for lane in 0..LANES {
            let d = [f.centre_xy[0] - cpx[lane], f.centre_xy[1] - cpy[lane], f.d_z];
            let [e1, e2, e3] = crate::ik::crank_coefficients::<M>(d, f.two_nxr, f.two_rperp, ch.e3_offset);
            (e[0][lane], e[1][lane], e[2][lane]) = (e1, e2, e3);
            disc[lane] = crate::ik::discriminant::<M>([e1, e2, e3]);
        }
        let root = disc.map(|x| x.max(0.0).sqrt());
        let (mut fraction, mut norm) = ([[0.0; LANES]; 2], [0.0; LANES]);
        for lane in 0..LANES {
            let (num, den) = crate::ik::tan_half_fraction([e[0][lane], e[1][lane], e[2][lane]], ch.branch, root[lane]);
            (fraction[0][lane], fraction[1][lane]) = (num, den);
            norm[lane] = M::madd(den, den, num * num);
        }
        for lane in 0..LANES {
            let (num, den) = (fraction[0][lane], fraction[1][lane]);
            // cos(alpha), sin(alpha) times norm = den^2 + num^2, which is never divided out where it
            // cancels (see `ChainAngles`).
            let (c, s) = (M::madd(den, den, -(num * num)), 2.0 * num * den);
            // Where the chain cannot close, NaN in the norm rather than a flag of its own: stage two tests the
            // norms anyway, and flags as bytes cost conversions to and from the vector unit's masks.
            let norm = if disc[lane] >= 0.0 { norm[lane] } else { f64::NAN };
            (out.c[lane], out.s[lane], out.norm[lane]) = (c, s, norm);
            // Jq's entry, homogeneous as c and s are.
            out.g[lane] = crate::pose::crank_jq::<M>([e[0][lane], e[1][lane], e[2][lane]], c, s);
        }
    }

    /// Stage one over the `count` (at most `N`) batches from batch `first` on, of the row `frame`:
    /// the servo angles, into `angles`. Stage two is [`RowKernel::finish`], batch by batch.
    ///
    /// The two stages run apart, each over the whole chunk: the divider bounds the kernel, and with the stages
    /// apart less work waits on each batch's square roots and divisions, so the next batches' can start
    /// sooner (a third, separate loop for lambda does not pay).
    #[inline(always)]
    pub(crate) fn servo_angles<M: MulAdd, const N: usize, const LINEAR: bool>(
        &self,
        frame: &RowFrame,
        first: usize,
        count: usize,
        angles: &mut ChunkAngles<N>,
    ) {
        let count = count.min(N);
        for k in 0..2 {
            for i in 0..count {
                self.chain_angles::<M, LINEAR>(k, &frame.chains[k], first + i, &mut angles.chains[k][i]);
            }
        }
    }

    /// Stage two for one chain in one lane, homogeneous (see [`ChainAngles`]): its row of Jx halved and
    /// negated (the factor -2 is put back by the caller) and its Jq entry, each times the chain's `norm`;
    /// whether both its joints are within the limit; and the smaller cosine of its two joint angles, also times
    /// `norm` (`finish` divides both chains' by one division).
    #[inline(always)]
    fn chain_row<M: MulAdd, const LINEAR: bool>(
        &self,
        k: usize,
        f: &ChainFrame,
        cols: [&Lanes; 4],
        servo: &ChainAngles,
        lane: usize,
    ) -> ChainRow {
        let (ch, [cpx, cpy, cux, cuy]) = (&self.chains[k], cols);
        let (c, s, n) = (servo.c[lane], servo.s[lane], servo.norm[lane]);
        // With a linear chain in the linkage, each chain's length-dependent terms as data, not as a select on its
        // kind (which keeps the loop unvectorised): with L = -g / 2 (a linear actuator's length, see
        // `ChainAngles`), the limit terms `cos(limit) |w|` are `a + b L` and the length factor is `p + q L`, whose
        // coefficients make them a crank's constants or a linear chain's lengths (see `ChainConsts::by_length`).
        let len = -0.5 * servo.g[lane];
        let [crank_a, crank_b, foot_a, foot_b, p, q] = ch.by_length;
        let limit_l = |a: f64, b: f64| if LINEAR { M::madd(b, len, a) } else { a };
        let (px, py) = (cpx[lane], cpy[lane]);
        // d, from the foot joint to the crank circle's centre (a linear chain's base), in the foot's frame.
        let d = [f.centre_xy[0] - px, f.centre_xy[1] - py, f.d_z];
        let csn = [c, s, n];
        // The rod and the joints' products, times norm (`pose.rs`): w . hc of the crank housing, and w . u of
        // the foot housing, which the foot's frame leaves at Rz(phi2) u0. A linear chain's zero `r_perp`, `nxr`
        // and housing parts across the axis leave w = d and d . h.
        let w = turned::<M>(d, f.r_perp, f.nxr, csn);
        let crank = crank_housing_dot::<M>(d, csn, &f.housing);
        let foot = dot::<M>(w, [cux[lane], cuy[lane], ch.u_z]);
        let within = (crank >= limit_l(crank_a, crank_b) * n) & (foot >= limit_l(foot_a, foot_b) * n);
        // `ServoArc::contains_scaled`: cos(alpha - centre) >= cos(half-width), times norm.
        let [arc_c, arc_s, arc_h] = ch.servo_arc;
        let servo_within = M::madd(c, arc_c, s * arc_s) >= arc_h * n;
        // A linear chain's keeps its length as a factor (`finish` divides it out with the norms): `inv_l` is 1.
        let cos_n = lesser(crank, foot) * ch.inv_l;
        let len_factor = if LINEAR { M::madd(q, len, p) } else { 1.0 };
        // In the kernel's frame a foot joint x = G o + P (P = Rz(q2) G (p - o)) turns about g = G y through the
        // origin and about z through G o.
        let ([g_y, g_z], o) = (self.first_axis, &self.offset);
        let x = [px + o[0], py + o[1], ch.x_z];
        // Their velocities per radian: g x x, with g's zero x left out, and z x P.
        let about_g = [M::madd(g_y, ch.x_z, -(g_z * x[1])), g_z * x[0], -(g_y * x[0])];
        let jx = jx_row_half::<M>(w, [about_g, [-py, px, 0.0]]);
        ChainRow { jx, jq: servo.g[lane], norm: n, within, servo_within, cos_n, len_factor }
    }

    /// Stage two of batch `first + i` (of the chunk whose [`RowKernel::servo_angles`] are `servo`): rods,
    /// joint cosines, Jacobians, `lambda` and the flags. With `mirror`, also [`Batch::lambda_mirror`]. With
    /// `valid_only`, a batch with no valid pose (most batches of a grid) is returned without `lambda` and
    /// `lambda_mirror` (left at zero): the summary reads them only where a pose is valid, and so saves two
    /// of the batch's four square roots and its one division. The flags are constants where the callers are
    /// compiled (the kernel is inlined), so the lane loops have no branch on them.
    ///
    /// The lane loops are written for the compiler's vectoriser, whose cost model is easily tipped: the
    /// flags are combined with `&`, not `&&` (with the short-circuits the first loop is judged not worth
    /// vectorising once the rest is behind the branch), and the branch comes after the second loop, not
    /// before it.
    #[inline(always)]
    pub(crate) fn finish<M: MulAdd, const N: usize, const LINEAR: bool>(
        &self,
        frame: &RowFrame,
        servo: &ChunkAngles<N>,
        first: usize,
        i: usize,
        mirror: bool,
        valid_only: bool,
    ) -> Batch {
        let servo = [&servo.chains[0][i], &servo.chains[1][i]];
        let cols = self.columns[first + i].each_ref().map(|c| [&c.p[0], &c.p[1], &c.u[0], &c.u[1]]);
        let mut out = Batch::default();
        // Jx's homogeneous rows (a, b) of chain 1 and (c, d) of chain 0, the Jq entries, the norms and
        // 1 / (n0 n1), from the first loop for the second.
        let (mut jx, mut jq, mut norm, mut inv) =
            ([[0.0; LANES]; 4], [[0.0; LANES]; 2], [[0.0; LANES]; 2], [0.0; LANES]);
        for lane in 0..LANES {
            // Rows of Jx: eq1 = chain of alpha2 (k = 1), eq2 = chain of alpha1 (k = 0).
            let (r0, r1) = (
                self.chain_row::<M, LINEAR>(0, &frame.chains[0], cols[0], servo[0], lane),
                self.chain_row::<M, LINEAR>(1, &frame.chains[1], cols[1], servo[1], lane),
            );
            ([jx[2][lane], jx[3][lane]], [jx[0][lane], jx[1][lane]]) = (r0.jx, r1.jx);
            (jq[0][lane], jq[1][lane], norm[0][lane], norm[1][lane]) = (r0.jq, r1.jq, r0.norm, r1.norm);
            let (n0, n1) = (r0.norm, r1.norm);
            let n01 = n0 * n1;
            // A chain that cannot close has a NaN norm (see `ChainAngles`), and a zero (or not finite) one would
            // make every homogeneous quantity zero (or NaN): not real.
            let is_real = (n0 > 0.0) & (n1 > 0.0) & n01.is_finite();
            out.real[lane] = is_real;
            // One division for both chains (with the maps the divider is busy with the batch's six other square
            // roots and divisions): the smaller cosine is min(cos0 n0 n1, cos1 n0 n1) / (n0 n1). With a linear
            // chain its factor L comes along (m = n L): min(cos0 m0 m1, cos1 m0 m1) / (m0 m1), and 1 / (n0 n1)
            // is 1 / (m0 m1) times L0 L1.
            let min_cos = if LINEAR {
                let (m0, m1) = (n0 * r0.len_factor, n1 * r1.len_factor);
                let inv_m = 1.0 / (m0 * m1);
                inv[lane] = inv_m * (r0.len_factor * r1.len_factor);
                lesser(r0.cos_n * m1, r1.cos_n * m0) * inv_m
            } else {
                inv[lane] = 1.0 / n01;
                lesser(r0.cos_n * n1, r1.cos_n * n0) * inv[lane]
            };
            out.min_joint_cos[lane] = if is_real { min_cos.clamp(-1.0, 1.0) } else { f64::NAN };
            let servos_within = r0.servo_within & r1.servo_within;
            out.valid[lane] = is_real & r0.within & r1.within & servos_within;
            out.beyond_servo[lane] = is_real & !servos_within;
        }
        // What lambda needs from the divider, gathered over the lanes first: |det Jx| and the squared
        // norms of J^T u for u = (1, 1) and (at the mirrored pose) u = (-1, 1).
        let (mut det_abs, mut norm_sq) = ([0.0; LANES], [[0.0; LANES]; 2]);
        // lambda where it is not a number: NaN where not real, +inf where Jx is singular, else 0.
        let mut undefined = [0.0; LANES];
        let scale = [self.chains[0].lambda_scale, self.chains[1].lambda_scale];
        for lane in 0..LANES {
            let [a, b, c, d] = [jx[0][lane], jx[1][lane], jx[2][lane], jx[3][lane]];
            let (g1, g2) = (jq[0][lane], jq[1][lane]);
            let (det, singular) = homogeneous_det::<M>([a, b, c, d], norm[0][lane], norm[1][lane]);
            det_abs[lane] = det.abs();
            // lambda = |J^T u| / sqrt 2, J^T u = -Jq^T Jx^-T u, for u = (1, 1); at the mirrored pose
            // J' = diag(-1, 1) J S (S swaps the servos), so lambda' is the same with u = (-1, 1).
            // lambda's columns of J scaled by the chains' lambda_scale (1 for cranks).
            let g = if LINEAR { [g1 * scale[0], g2 * scale[1]] } else { [g1, g2] };
            norm_sq[0][lane] = lambda_numerator_sq::<M, false>([a, b, c, d], g);
            if mirror {
                norm_sq[1][lane] = lambda_numerator_sq::<M, true>([a, b, c, d], g);
            }
            let is_real = out.real[lane];
            out.singular[lane] = out.valid[lane] & singular;
            out.valid[lane] &= !singular;
            undefined[lane] = if !is_real {
                f64::NAN
            } else if singular {
                f64::INFINITY
            } else {
                0.0
            };
            // The maps divide the norms out (dead code, divisions and all, where only the summary is asked for).
            out.det_jx[lane] = if is_real { 4.0 * det * inv[lane] } else { f64::NAN };
            out.det_jq[lane] = if is_real { -g1 * g2 * inv[lane] } else { f64::NAN };
        }
        if valid_only && !out.valid.iter().any(|&v| v) {
            return out;
        }
        // One reciprocal for both lambdas. With Jx halved, the numerator is halved and det quartered:
        // lambda = (|t| / 2) / (sqrt 2 |det|), in powers of two, exactly; the norms n0 n1 of t and det cancel.
        let inv_det = det_abs.map(|d| 1.0 / d);
        let roots = [norm_sq[0].map(f64::sqrt), if mirror { norm_sq[1].map(f64::sqrt) } else { [0.0; LANES] }];
        for lane in 0..LANES {
            let scale = (0.5 * std::f64::consts::FRAC_1_SQRT_2) * inv_det[lane];
            let defined = |lambda: f64| if undefined[lane] == 0.0 { lambda } else { undefined[lane] };
            out.lambda[lane] = defined(roots[0][lane] * scale);
            if mirror {
                out.lambda_mirror[lane] = defined(roots[1][lane] * scale);
            }
        }
        out
    }
}

/// Both chains' [`ChainColumns`] on the `phi2` axis, for the chains' foot joints `p` and foot housings `u0`
/// (`feet`), on the widest vector unit this CPU has: every grid call makes them (see `eval_rows_into`).
/// Every path does the same separate multiplies and adds, so all give the same bits.
fn column_tables(feet: &[([f64; 3], [f64; 3]); 2], phi2: &Axis) -> Vec<[ChainColumns; 2]> {
    struct Tables<'a>(&'a [([f64; 3], [f64; 3]); 2], &'a Axis);
    impl crate::simd::Kernel for Tables<'_> {
        type Output = Vec<[ChainColumns; 2]>;
        // Separate multiplies and adds on every path (no `M`), so that all give the same bits.
        #[inline(always)]
        fn run<M: MulAdd>(self) -> Self::Output {
            column_tables_portable(self.0, self.1)
        }
    }
    crate::simd::dispatch(Tables(feet, phi2))
}

#[inline(always)]
fn column_tables_portable(feet: &[([f64; 3], [f64; 3]); 2], phi2: &Axis) -> Vec<[ChainColumns; 2]> {
    let zero = ChainColumns { p: [[0.0; LANES]; 2], u: [[0.0; LANES]; 2] };
    let mut columns = vec![[zero; 2]; phi2.len.div_ceil(LANES)];
    // Loops over lanes, not `array::map`: the maps' closures are not inlined, and copy their arrays.
    for (b, batch) in columns.iter_mut().enumerate() {
        let mut angles = [0.0; LANES];
        for (l, angle) in angles.iter_mut().enumerate() {
            // Padding repeats the last column; its lanes are never reported.
            *angle = phi2.value((b * LANES + l).min(phi2.len - 1));
        }
        let (s2, c2) = crate::simd::trig::sin_cos_lanes(angles);
        for (chain, (p, u)) in batch.iter_mut().zip(feet) {
            for l in 0..LANES {
                chain.p[0][l] = c2[l] * p[0] - s2[l] * p[1];
                chain.p[1][l] = s2[l] * p[0] + c2[l] * p[1];
                chain.u[0][l] = c2[l] * u[0] - s2[l] * u[1];
                chain.u[1][l] = s2[l] * u[0] + c2[l] * u[1];
            }
        }
    }
    columns
}

/// The smaller of `a` and `b`, for numbers that are not NaN where the result is read: one vector instruction,
/// where `f64::min`, which passes over a NaN, takes three.
#[inline(always)]
fn lesser(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Plain;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The homogeneous singularity test decides as the plain one does, for norms far apart (where weights
    /// put on the wrong rows would flip it) and determinants on both sides of the threshold.
    #[test]
    fn homogeneous_singularity_test_is_the_plain_one() {
        let k = crate::pose::SINGULAR_RELATIVE_DET;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut decided = [0, 0];
        for _ in 0..20_000 {
            let (n0, n1) = (10f64.powf(rng.random_range(-4.0..4.0)), 10f64.powf(rng.random_range(-4.0..4.0)));
            let [a, b, c]: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            // d puts the plain determinant at a chosen multiple of the threshold.
            let target = k * 10f64.powf(rng.random_range(-3.0..3.0)) * rng.random_range(1.0..2.0);
            let plain_sq = |d: f64| a * a + b * b + c * c + d * d;
            let d = if a.abs() > 1e-3 { (target * plain_sq(0.0) + b * c) / a } else { continue };
            let plain_det = a * d - b * c;
            let plain_singular = !(plain_det.abs() > k * plain_sq(d));
            if (plain_det.abs() / (k * plain_sq(d)) - 1.0).abs() < 1e-6 {
                continue; // on the threshold, rounding decides
            }
            let (det, singular) = homogeneous_det::<Plain>([a * n1, b * n1, c * n0, d * n0], n0, n1);
            assert!(
                (det - plain_det * n0 * n1).abs() <= 1e-12 * (plain_det * n0 * n1).abs().max(1e-300) + 1e-9 * n0 * n1
            );
            assert_eq!(singular, plain_singular, "n0 {n0} n1 {n1} det {plain_det}");
            decided[singular as usize] += 1;
        }
        assert!(decided[0] > 1000 && decided[1] > 1000, "{decided:?}");
    }
}

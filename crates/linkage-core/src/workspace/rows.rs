//! A grid's rows: each row's sink (the sums, and the maps it writes), the row loop over the kernel's batches,
//! and the rows of one evaluation in order.

use std::marker::PhantomData;
use std::mem::MaybeUninit;

use super::kernel::{Batch, ChunkAngles, RowFrame, RowKernel, CHUNK, LANES};
use super::{Grid, WorkspaceMapsOut, WorkspaceSummary};
use crate::control::{Control, Progress};
use crate::error::{LinkageError, Result};
use crate::model::geometry::Linkage;

#[derive(Debug, Clone, Copy, Default)]
pub(super) struct RowSums {
    n_real: usize,
    n_valid: usize,
    n_valid_singular: usize,
    n_beyond_servo: usize,
    lambda_sum: f64,
}

/// A row's [`RowSums`] while it is being solved: one partial sum per kernel lane, so that adding a batch is
/// a few vector additions instead of a chain of scalar ones, one after the other. The lanes are added up in
/// lane order at the end of the row, so the order of the additions does not depend on the vector width.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(64))]
pub(super) struct LaneSums {
    n_real: [usize; LANES],
    n_valid: [usize; LANES],
    n_valid_singular: [usize; LANES],
    n_beyond_servo: [usize; LANES],
    lambda_sum: [f64; LANES],
}

impl LaneSums {
    /// Lanes `0..n` of a kernel batch, of its mirrored row with `MIRRORED` (see [`RowSink::push`]); a mirrored
    /// row's `n_real` and `n_valid` are left at zero (see below).
    #[inline(always)]
    fn add<const MIRRORED: bool>(&mut self, out: &Batch, n: usize) {
        for lane in 0..LANES {
            let counted = lane < n;
            let valid = counted & out.valid[lane];
            let lambda = out.lambda_at::<MIRRORED>()[lane];
            let finite = lambda.is_finite();
            // A mirrored row's flags are its partner's, and so are its counts (`eval_row_portable` takes them
            // from the partner): it adds up only what depends on its own `lambda`.
            // `Jx` is singular at a pose iff at its mirror image: the singular count is the partner's too.
            if !MIRRORED {
                self.n_real[lane] += (counted & out.real[lane]) as usize;
                self.n_valid[lane] += valid as usize;
                self.n_valid_singular[lane] += (counted & out.singular[lane]) as usize;
            }
            // Adding +0.0 leaves a sum of non-negative numbers unchanged.
            self.lambda_sum[lane] += if valid & finite { lambda } else { 0.0 };
        }
        // Counted apart, and only in a batch that has one: most batches have no pose beyond servo travel (none
        // without travel limits), and a fourth count in the loop above tips the vectoriser.
        if !MIRRORED && out.beyond_servo.iter().any(|&b| b) {
            for lane in 0..n.min(LANES) {
                self.n_beyond_servo[lane] += out.beyond_servo[lane] as usize;
            }
        }
    }

    /// The mirrored row's part of [`LaneSums::add`]: `lambda` where valid, the flags being the partner's.
    #[inline(always)]
    fn add_lambda(&mut self, valid: &[bool; LANES], lambda: &[f64; LANES], n: usize) {
        for lane in 0..LANES {
            let valid = (lane < n) & valid[lane];
            self.lambda_sum[lane] += if valid & lambda[lane].is_finite() { lambda[lane] } else { 0.0 };
        }
    }

    #[inline(always)]
    fn total(&self) -> RowSums {
        RowSums {
            n_real: self.n_real.iter().sum(),
            n_valid: self.n_valid.iter().sum(),
            n_valid_singular: self.n_valid_singular.iter().sum(),
            n_beyond_servo: self.n_beyond_servo.iter().sum(),
            lambda_sum: self.lambda_sum.iter().fold(0.0, |sum, &x| sum + x),
        }
    }
}

/// What a row loop must produce besides the sums: nothing (the optimiser's objective), every map, or each
/// point's smallest joint-angle cosine.
pub(super) trait RowSink {
    /// Whether the sink needs [`Batch::max_joint_angle`].
    const ANGLES: bool = false;
    /// Whether the sink writes per-point maps (anything besides the sums).
    const MAPS: bool = true;
    /// Whether the sink reads `lambda` where a pose is not valid (else batches without a valid pose skip
    /// it: the `valid_only` of [`RowKernel::finish`]).
    const EVERY_LAMBDA: bool = true;
    /// Lanes `0..n` of `out`, the batch whose first column is `start`; with `MIRRORED`, as the batch of
    /// the mirrored row (whose `lambda` is `out.lambda_mirror`, everything else the same). A flag, not a
    /// copy of the batch with the other `lambda`, which the maps would pay for on every batch.
    fn push<const MIRRORED: bool>(&mut self, start: usize, out: &Batch, n: usize);
    /// The row's totals; a mirrored row's without `n_real` and `n_valid`, which `eval_row_portable` takes
    /// from its partner.
    fn sums(&self) -> RowSums;
    /// [`RowSink::push`] of the batch to this sink and, as the mirrored row's, to `mirror`.
    #[inline(always)]
    fn push_with_mirror(&mut self, mirror: &mut Self, start: usize, out: &Batch, n: usize) {
        self.push::<false>(start, out, n);
        mirror.push::<true>(start, out, n);
    }
}

pub(super) struct SumOnly(pub(super) LaneSums);
impl RowSink for SumOnly {
    const MAPS: bool = false;
    const EVERY_LAMBDA: bool = false;
    #[inline(always)]
    fn sums(&self) -> RowSums {
        self.0.total()
    }
    #[inline(always)]
    fn push<const MIRRORED: bool>(&mut self, _start: usize, out: &Batch, n: usize) {
        self.0.add::<MIRRORED>(out, n);
    }
    /// Both sums from the batch in registers: the mirrored row's `lambda` straight from `out`, with no copy
    /// of the batch (which, through memory, cost a fifth of the half grid's time).
    #[inline(always)]
    fn push_with_mirror(&mut self, mirror: &mut Self, _start: usize, out: &Batch, n: usize) {
        self.0.add::<false>(out, n);
        mirror.0.add_lambda(&out.valid, &out.lambda_mirror, n);
    }
}

/// The summary and one row of each map (a [`WorkspaceMapsOut`] of the row's entries).
pub(super) struct SumAndMaps<'a>(LaneSums, WorkspaceMapsOut<'a>);
impl RowSink for SumAndMaps<'_> {
    const ANGLES: bool = true;
    #[inline(always)]
    fn sums(&self) -> RowSums {
        self.0.total()
    }
    #[inline(always)]
    fn push<const MIRRORED: bool>(&mut self, start: usize, out: &Batch, n: usize) {
        self.0.add::<MIRRORED>(out, n);
        let m = &mut self.1;
        let span = start..start + n;
        copy_lanes(&mut m.real[span.clone()], &out.real);
        copy_lanes(&mut m.valid[span.clone()], &out.valid);
        copy_lanes(&mut m.beyond_servo[span.clone()], &out.beyond_servo);
        copy_lanes(&mut m.lambda[span.clone()], out.lambda_at::<MIRRORED>());
        copy_lanes(&mut m.det_jx[span.clone()], &out.det_jx);
        copy_lanes(&mut m.det_jq[span.clone()], &out.det_jq);
        copy_lanes(&mut m.max_joint_angle[span], &out.max_joint_angle);
    }
}

/// The first `dst.len()` lanes into `dst`: a whole batch as one fixed-size copy (vector moves), a row's
/// last, partial batch lane by lane over a fixed count (a `copy_from_slice` of a run-time length is a
/// `memcpy` call, per row and map).
#[inline(always)]
fn copy_lanes<T: Copy>(dst: &mut [MaybeUninit<T>], src: &[T; LANES]) {
    match <&mut [MaybeUninit<T>; LANES]>::try_from(&mut *dst) {
        Ok(whole) => *whole = src.map(MaybeUninit::new),
        Err(_) => {
            let n = dst.len();
            for (k, &value) in src.iter().enumerate() {
                if k < n {
                    dst[k].write(value);
                }
            }
        }
    }
}

/// One per-point quantity of a kernel batch, written as a map by [`SumAndMap`].
pub(super) trait BatchMap {
    type Value: Copy;
    fn of(batch: &Batch) -> &[Self::Value; LANES];
}

/// Each point's smallest joint-angle cosine (the optimiser's continuous constraint measure).
pub(super) struct MinJointCos;
impl BatchMap for MinJointCos {
    type Value = f64;
    #[inline(always)]
    fn of(batch: &Batch) -> &[f64; LANES] {
        &batch.min_joint_cos
    }
}

/// Whether both chains have real IK (the real-solution map).
pub(super) struct Real;
impl BatchMap for Real {
    type Value = bool;
    #[inline(always)]
    fn of(batch: &Batch) -> &[bool; LANES] {
        &batch.real
    }
}

/// Summary plus one map, `M`'s quantity.
pub(super) struct SumAndMap<'a, M: BatchMap>(LaneSums, &'a mut [MaybeUninit<M::Value>]);
impl<M: BatchMap> RowSink for SumAndMap<'_, M> {
    const EVERY_LAMBDA: bool = false;
    #[inline(always)]
    fn sums(&self) -> RowSums {
        self.0.total()
    }
    #[inline(always)]
    fn push<const MIRRORED: bool>(&mut self, start: usize, out: &Batch, n: usize) {
        self.0.add::<MIRRORED>(out, n);
        copy_lanes(&mut self.1[start..start + n], M::of(out));
    }
}

/// Chunks of sinks that write maps have half the size: smaller chunks (4 to 7 batches alike) suit them, and
/// the summary gains nothing from them.
const HALF: usize = CHUNK / 2;

/// Stage one's results for a chunk, of either size: zeroed once per evaluation, not once per row (stage one
/// writes every entry stage two reads).
#[derive(Default)]
pub(super) struct RowScratch {
    full: ChunkAngles<CHUNK>,
    half: ChunkAngles<HALF>,
}

/// One row of the grid on the widest vector unit this CPU has ([`crate::simd::dispatch`]), and with `mirror`
/// the row of `-phi1` too (see [`Linkage::is_z_mirror_symmetric`]).
fn eval_row<S: RowSink>(
    kernel: &RowKernel,
    phi1: f64,
    sink: &mut S,
    mirror: Option<&mut S>,
    scratch: &mut RowScratch,
) -> (RowSums, Option<RowSums>) {
    struct Row<'a, 'b, S> {
        kernel: &'a RowKernel,
        phi1: f64,
        sink: &'b mut S,
        mirror: Option<&'b mut S>,
        scratch: &'b mut RowScratch,
    }
    impl<S: RowSink> crate::simd::Kernel for Row<'_, '_, S> {
        type Output = (RowSums, Option<RowSums>);
        #[inline(always)]
        fn run<M: crate::simd::MulAdd>(self) -> Self::Output {
            eval_row_portable::<S, M>(self.kernel, self.phi1, self.sink, self.mirror, self.scratch)
        }
    }
    crate::simd::dispatch(Row { kernel, phi1, sink, mirror, scratch })
}

/// One row of the grid: fixed `phi1`, every `phi2` column, in batches of the kernel.
#[inline(always)]
pub(super) fn eval_row_portable<S: RowSink, M: crate::simd::MulAdd>(
    kernel: &RowKernel,
    phi1: f64,
    sink: &mut S,
    mut mirror: Option<&mut S>,
    scratch: &mut RowScratch,
) -> (RowSums, Option<RowSums>) {
    let frame = kernel.row_frame(phi1);
    // The mirror flag as a constant of each copy: a run-time flag inside the lane loops keeps the compiler
    // from vectorising them.
    // Sinks that write maps run chunks of half the size (`HALF`).
    // A linear chain, the same way: a copy with its selects, and the crank linkages' copy without them.
    let (full, half) = (&mut scratch.full, &mut scratch.half);
    match (mirror.as_deref_mut(), S::MAPS, kernel.any_linear()) {
        (None, true, false) => eval_chunks::<S, M, false, HALF, false>(kernel, &frame, sink, None, half),
        (None, false, false) => eval_chunks::<S, M, false, CHUNK, false>(kernel, &frame, sink, None, full),
        (Some(m), true, false) => eval_chunks::<S, M, true, HALF, false>(kernel, &frame, sink, Some(m), half),
        (Some(m), false, false) => eval_chunks::<S, M, true, CHUNK, false>(kernel, &frame, sink, Some(m), full),
        (None, true, true) => eval_chunks::<S, M, false, HALF, true>(kernel, &frame, sink, None, half),
        (None, false, true) => eval_chunks::<S, M, false, CHUNK, true>(kernel, &frame, sink, None, full),
        (Some(m), true, true) => eval_chunks::<S, M, true, HALF, true>(kernel, &frame, sink, Some(m), half),
        (Some(m), false, true) => eval_chunks::<S, M, true, CHUNK, true>(kernel, &frame, sink, Some(m), full),
    }
    // The totals here, in the vector code: added up outside it, by scalar loads of the lane sums that vector
    // stores have just written, each row stalls on the stores.
    let row = sink.sums();
    // The mirrored row has the same flags (see `LaneSums::add`).
    (
        row,
        mirror.map(|m| RowSums {
            n_real: row.n_real,
            n_valid: row.n_valid,
            n_valid_singular: row.n_valid_singular,
            n_beyond_servo: row.n_beyond_servo,
            ..m.sums()
        }),
    )
}

/// The row's batches, chunk by chunk: stage one over the chunk, then stage two batch by batch into the sinks.
#[inline(always)]
fn eval_chunks<S: RowSink, M: crate::simd::MulAdd, const MIRROR: bool, const N: usize, const LINEAR: bool>(
    kernel: &RowKernel,
    frame: &RowFrame,
    sink: &mut S,
    mut mirror: Option<&mut S>,
    angles: &mut ChunkAngles<N>,
) {
    // The chunk's batches, for the sinks that write maps: zeroed once per row, not per chunk.
    let mut buffer = [Batch::default(); N];
    for first in (0..kernel.batches()).step_by(N) {
        let count = (kernel.batches() - first).min(N);
        kernel.servo_angles::<M, N, LINEAR>(frame, first, count, angles);
        if S::MAPS {
            // Sinks that write maps: the chunk's batches first, then the writes. Pushed one by one, the
            // compiler leaves stage two unvectorised.
            let buffer = &mut buffer[..count];
            for (i, out) in buffer.iter_mut().enumerate() {
                *out = kernel.finish::<M, N, LINEAR>(frame, angles, first, i, MIRROR, !S::EVERY_LAMBDA);
            }
            if S::ANGLES {
                // The arc cosines over the whole chunk, apart from stage two, and with the path's multiply-adds:
                // both make the maps faster (than inside stage two's lane loop, and than separate multiplies
                // and adds).
                for out in buffer.iter_mut() {
                    for lane in 0..LANES {
                        out.max_joint_angle[lane] = crate::simd::trig::acos::<M>(out.min_joint_cos[lane]);
                    }
                }
            }
            for (i, out) in buffer.iter().enumerate() {
                push(kernel, first + i, out, sink, &mut mirror);
            }
        } else {
            // The summary alone: each batch straight to the sums while it is in registers, not through a buffer.
            for i in 0..count {
                push(
                    kernel,
                    first + i,
                    &kernel.finish::<M, N, LINEAR>(frame, angles, first, i, MIRROR, !S::EVERY_LAMBDA),
                    sink,
                    &mut mirror,
                );
            }
        }
    }
}

/// Batch `b` of a row to its sink, and to the mirrored row's.
#[inline(always)]
fn push<S: RowSink>(kernel: &RowKernel, b: usize, out: &Batch, sink: &mut S, mirror: &mut Option<&mut S>) {
    // Everything but lambda is the same at the mirrored pose, and the mirror's sink reads `lambda_mirror`
    // (it counts only what depends on it, see `LaneSums::add`).
    match mirror {
        Some(mirror) => sink.push_with_mirror(mirror, b * LANES, out, kernel.lanes_in(b)),
        None => sink.push::<false>(b * LANES, out, kernel.lanes_in(b)),
    }
}

/// The next row of `len` entries cut from `rest`: its first entries, or with `from_back` its last; `rest`
/// keeps the others.
fn take_row<'a, T>(rest: &mut &'a mut [T], len: usize, from_back: bool) -> &'a mut [T] {
    let all = std::mem::take(rest);
    let at = if from_back { all.len() - len } else { len };
    let (front, back) = all.split_at_mut(at);
    let (row, left) = if from_back { (back, front) } else { (front, back) };
    *rest = left;
    row
}

/// Where a grid evaluation puts its rows' results: a [`RowSink`] per row, taken from the front (rows
/// `0, 1, ...`) or, for the mirrored rows, from the back (rows `n - 1, n - 2, ...`).
pub(super) trait RowOutputs {
    type Sink: RowSink;
    /// The sink of the next row from the front, or with `from_back` from the back.
    fn row(&mut self, row_len: usize, from_back: bool) -> Self::Sink;
}

/// The summary alone.
pub(super) struct SumOutputs;
impl RowOutputs for SumOutputs {
    type Sink = SumOnly;
    fn row(&mut self, _row_len: usize, _from_back: bool) -> SumOnly {
        SumOnly(LaneSums::default())
    }
}

/// The summary and every map: the rows not yet handed out.
pub(super) struct MapOutputs<'a>(pub(super) WorkspaceMapsOut<'a>);
impl<'a> RowOutputs for MapOutputs<'a> {
    type Sink = SumAndMaps<'a>;
    fn row(&mut self, len: usize, from_back: bool) -> SumAndMaps<'a> {
        let m = &mut self.0;
        let row = WorkspaceMapsOut {
            real: take_row(&mut m.real, len, from_back),
            valid: take_row(&mut m.valid, len, from_back),
            beyond_servo: take_row(&mut m.beyond_servo, len, from_back),
            lambda: take_row(&mut m.lambda, len, from_back),
            max_joint_angle: take_row(&mut m.max_joint_angle, len, from_back),
            det_jx: take_row(&mut m.det_jx, len, from_back),
            det_jq: take_row(&mut m.det_jq, len, from_back),
        };
        SumAndMaps(LaneSums::default(), row)
    }
}

/// The summary and one map, `M`'s quantity: the rows not yet handed out.
pub(super) struct MapOutput<'a, M: BatchMap>(&'a mut [MaybeUninit<M::Value>], PhantomData<M>);
impl<'a, M: BatchMap> MapOutput<'a, M> {
    pub(super) fn new(map: &'a mut [MaybeUninit<M::Value>]) -> Self {
        Self(map, PhantomData)
    }
}
impl<'a, M: BatchMap> RowOutputs for MapOutput<'a, M> {
    type Sink = SumAndMap<'a, M>;
    fn row(&mut self, len: usize, from_back: bool) -> SumAndMap<'a, M> {
        SumAndMap(LaneSums::default(), take_row(&mut self.0, len, from_back))
    }
}

/// Every row of the grid into `outputs`, on the calling thread; the row sums are combined in row order.
/// With `mirrored` only the rows up to the middle are solved, row `i` giving its partner `n - 1 - i` too
/// (the centre row of an odd count has none). `outputs` holds exactly one row per grid row.
/// `control` is asked before each row, and ends the evaluation with [`LinkageError::Interrupted`] once it asks to
/// stop; it is told of each row solved.
pub(super) fn eval_rows_into<O: RowOutputs>(
    linkage: &Linkage,
    joint_limit: f64,
    grid: &Grid,
    mirrored: bool,
    mut outputs: O,
    control: &dyn Control,
) -> Result<WorkspaceSummary> {
    let n = grid.phi1.len;
    let row_len = grid.phi2.len;
    let solved = if mirrored { n.div_ceil(2) } else { n };
    let kernel = RowKernel::new(linkage, &grid.phi2, joint_limit);
    let mut scratch = RowScratch::default();
    let mut rows: Vec<(RowSums, Option<RowSums>)> = Vec::with_capacity(solved);
    for i in 0..solved {
        if control.should_stop() {
            return Err(LinkageError::Interrupted);
        }
        // Row i from the front; its partner n - 1 - i, taken in the order n - 1, n - 2, ..., from the back.
        let mut sink = outputs.row(row_len, false);
        let mut mirror = (mirrored && n - 1 - i != i).then(|| outputs.row(row_len, true));
        rows.push(eval_row(&kernel, grid.phi1.value(i), &mut sink, mirror.as_mut(), &mut scratch));
        control.progress(Progress::steps(i + 1, solved));
    }
    let in_order =
        (0..n).map(|i| if i < solved { rows[i].0 } else { rows[n - 1 - i].1.expect("a solved row's partner") });
    Ok(summarize(in_order, grid.len()))
}

pub(super) fn summarize(rows: impl Iterator<Item = RowSums>, n_total: usize) -> WorkspaceSummary {
    let mut t = RowSums::default();
    for r in rows {
        t.n_real += r.n_real;
        t.n_valid += r.n_valid;
        t.n_valid_singular += r.n_valid_singular;
        t.n_beyond_servo += r.n_beyond_servo;
        t.lambda_sum += r.lambda_sum;
    }
    // A singular pose is not valid, so every valid lambda is finite and so is eta.
    let eta = (t.n_valid > 0).then(|| t.lambda_sum / t.n_valid as f64);
    WorkspaceSummary {
        w: t.n_valid as f64 / n_total as f64,
        eta,
        n_real: t.n_real,
        n_valid: t.n_valid,
        n_total,
        n_valid_singular: t.n_valid_singular,
        n_beyond_servo: t.n_beyond_servo,
    }
}

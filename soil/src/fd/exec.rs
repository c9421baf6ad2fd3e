//! How a block's work is run: the thread pool (or none), the field
//! arrays, and their slicing into per-y-plane work items.

use rayon::prelude::*;

use std::sync::Arc;

use crate::model::{Geometry, HALO};

#[derive(Clone)]
pub(super) enum Exec {
    Seq,
    Pool(Arc<rayon::ThreadPool>),
}

impl Exec {
    /// Run `f` inside the pool; its argument says whether rayon's parallel
    /// iterators may be used.
    pub(super) fn install<R: Send>(&self, f: impl FnOnce(bool) -> R + Send) -> R {
        match self {
            Exec::Seq => f(false),
            Exec::Pool(p) => p.install(|| f(true)),
        }
    }

    pub(super) fn for_each<T: Send, F: Fn(T) + Sync + Send>(&self, items: Vec<T>, f: F) {
        match self {
            Exec::Seq => items.into_iter().for_each(f),
            Exec::Pool(p) => p.install(|| items.into_par_iter().for_each(f)),
        }
    }
}

/// A zeroed field array. On x86_64 Linux the kernel is asked to back it
/// with transparent huge pages (`madvise(MADV_HUGEPAGE)`; a hint, ignored
/// where THP is off): the stencils walk about twenty rows in different 4 KB
/// pages at once.
pub(super) fn field(len: usize) -> Vec<f32> {
    let v = vec![0.0f32; len];
    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    {
        const HUGE: usize = 2 << 20;
        let (a, b) = (v.as_ptr() as usize, v.as_ptr() as usize + 4 * len);
        let lo = a.div_ceil(HUGE) * HUGE;
        if b > lo + HUGE {
            let n = (b - lo) / HUGE * HUGE;
            // SAFETY: madvise(2) (syscall 28, MADV_HUGEPAGE = 14) on whole
            // pages inside this live allocation only changes how the kernel
            // backs them; the result is ignored (it is a hint).
            unsafe {
                std::arch::asm!(
                    "syscall",
                    inlateout("rax") 28usize => _,
                    in("rdi") lo,
                    in("rsi") n,
                    in("rdx") 14usize,
                    lateout("rcx") _,
                    lateout("r11") _,
                    options(nostack)
                );
            }
        }
    }
    v
}

pub(super) fn planes(
    a: &mut [f32],
    plane_len: usize,
    skip: usize,
    count: usize,
) -> Vec<&mut [f32]> {
    a.chunks_mut(plane_len).skip(skip).take(count).collect()
}

/// The planes `skip..skip + count` (each `plane_len` long) of N fields,
/// grouped by plane: item j holds plane j of every field.
pub(super) fn plane_sets<const N: usize>(
    fields: &mut [Vec<f32>; N],
    plane_len: usize,
    skip: usize,
    count: usize,
) -> Vec<[&mut [f32]; N]> {
    transpose(fields.each_mut().map(|f| planes(f, plane_len, skip, count)))
}

/// The y planes a block's arrays hold of N fields with halo (geometry
/// `g`, [`Geometry::stored`]), each with its index j in the whole grid.
pub(super) fn stored_planes<'a, const N: usize>(
    fields: &'a mut [Vec<f32>; N],
    g: &Geometry,
) -> impl Iterator<Item = (usize, [&'a mut [f32]; N])> {
    let (first, end) = g.stored();
    plane_sets(fields, g.plane_len(), HALO, end - first)
        .into_iter()
        .enumerate()
        .map(move |(q, p)| (first + q, p))
}

pub(super) fn transpose<const N: usize>(vs: [Vec<&mut [f32]>; N]) -> Vec<[&mut [f32]; N]> {
    let n = vs[0].len();
    let mut its = vs.map(|v| v.into_iter());
    (0..n)
        .map(|_| std::array::from_fn(|q| its[q].next().expect("same length")))
        .collect()
}

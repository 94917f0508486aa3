//! Loads and stores of one batch of cells along a lattice row, across the periodic edge of the
//! row, for the vectorised sweep of [`super::solver`].

use super::storage::Storage;

/// `x` wrapped into `0..nx` for `-nx <= x < 2 nx`.
#[inline(always)]
fn wrap(x: isize, nx: usize) -> usize {
    let n = nx as isize;
    (if x < 0 {
        x + n
    } else if x >= n {
        x - n
    } else {
        x
    }) as usize
}

/// Reads `L` consecutive cells of a row, starting at `x0` (periodic in x, `L <= nx`), from
/// `src + row`, converted to the collision arithmetic type.
///
/// # Safety
/// `row .. row + nx` must be in bounds of `src`.
#[inline(always)]
pub(super) unsafe fn load_row<T: Storage, const L: usize>(
    src: *const T,
    row: usize,
    x0: isize,
    nx: usize,
    dst: &mut [T::Real; L],
) {
    if x0 >= 0 && x0 as usize + L <= nx {
        // The common case: a fixed-length contiguous load (vector moves).
        let s = std::slice::from_raw_parts(src.add(row + x0 as usize), L);
        for l in 0..L {
            dst[l] = s[l].get();
        }
    } else if x0 == -1 {
        // The first batch of a row reaching back over the periodic edge: one cell from the end
        // of the row, then a contiguous block.
        dst[0] = (*src.add(row + nx - 1)).get();
        let s = std::slice::from_raw_parts(src.add(row), L - 1);
        for l in 1..L {
            dst[l] = s[l - 1].get();
        }
    } else if x0 as usize + L == nx + 1 {
        // The last batch reaching over the end: a contiguous block, then the row's first cell.
        let s = std::slice::from_raw_parts(src.add(row + x0 as usize), L - 1);
        for l in 0..L - 1 {
            dst[l] = s[l].get();
        }
        dst[L - 1] = (*src.add(row)).get();
    } else {
        // Rows shorter than two batches: wrap by one period (|x0| <= nx), no division.
        for (l, v) in dst.iter_mut().enumerate() {
            *v = (*src.add(row + wrap(x0 + l as isize, nx))).get();
        }
    }
}

/// Writes `L` cells to a row starting at `x0` (periodic in x, `L <= nx`): the inverse of
/// [`load_row`].
///
/// # Safety
/// `row .. row + nx` must be in bounds of `dst`.
#[inline(always)]
pub(super) unsafe fn store_row<T: Storage, const L: usize>(
    dst: *mut T,
    row: usize,
    x0: isize,
    nx: usize,
    src: &[T::Real; L],
) {
    if x0 >= 0 && x0 as usize + L <= nx {
        let d = std::slice::from_raw_parts_mut(dst.add(row + x0 as usize), L);
        for l in 0..L {
            d[l] = T::put(src[l]);
        }
    } else if x0 == -1 {
        *dst.add(row + nx - 1) = T::put(src[0]);
        let d = std::slice::from_raw_parts_mut(dst.add(row), L - 1);
        for l in 1..L {
            d[l - 1] = T::put(src[l]);
        }
    } else if x0 as usize + L == nx + 1 {
        let d = std::slice::from_raw_parts_mut(dst.add(row + x0 as usize), L - 1);
        for l in 0..L - 1 {
            d[l] = T::put(src[l]);
        }
        *dst.add(row) = T::put(src[L - 1]);
    } else {
        for (l, v) in src.iter().enumerate() {
            *dst.add(row + wrap(x0 + l as isize, nx)) = T::put(*v);
        }
    }
}

"""Inline 3-vector algebra for the kernels: ``M x``, ``R v``, ``R^T v``, ``a x b``, ``w x J w``,
and the Newton step back onto SO(3) (``project_to_so3``).

Every helper takes scalars (vector components) and whole arrays (a (3, 3) matrix or a
row-major (9,) rotation, possibly at an offset inside a state vector), never slices, and
returns a tuple of three floats. numba
inlines them into the calling kernel (``inline="always"``), so a kernel that uses them
compiles to the same machine code as one that spells the products out.

Each helper fixes its floating-point evaluation order, stated in its docstring: sums
run left to right, ``(a + b) + c``. A kernel rewritten with them therefore gives
results bitwise equal to the element-by-element formulas they replace.
"""

from ._jit import kernel, small_kernel

__all__ = ["mat3_vec", "add_mat3_vec", "rot_vec", "rot_t_vec", "add_rot_t_vec", "cross",
           "gyroscopic", "PROJECTED_R", "project_to_so3"]

#: ``_jit.small_kernel``: IEEE-exact, cached, inlined at numba-IR level into the caller
inline = small_kernel


@inline
def mat3_vec(M, x0, x1, x2):
    """``y = M x`` for a (3, 3) array ``M``: ``y_i = (M_i0 x0 + M_i1 x1) + M_i2 x2``."""
    return (M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2,
            M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2,
            M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2)


@inline
def add_mat3_vec(b0, b1, b2, M, x0, x1, x2):
    """``y = b + M x``, evaluated ``y_i = ((b_i + M_i0 x0) + M_i1 x1) + M_i2 x2``."""
    return (b0 + M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2,
            b1 + M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2,
            b2 + M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2)


@inline
def rot_vec(R, x0, x1, x2, at=0):
    """``y = R x`` for a row-major rotation stored at ``R[at:at+9]``.

    ``y_i = (R[at+3i] x0 + R[at+3i+1] x1) + R[at+3i+2] x2``; ``at`` reads a rotation inside a
    longer state vector without slicing it.
    """
    return (R[at] * x0 + R[at + 1] * x1 + R[at + 2] * x2,
            R[at + 3] * x0 + R[at + 4] * x1 + R[at + 5] * x2,
            R[at + 6] * x0 + R[at + 7] * x1 + R[at + 8] * x2)


@inline
def rot_t_vec(R, x0, x1, x2, at=0):
    """``y = R^T x`` for a row-major rotation stored at ``R[at:at+9]``.

    ``y_i = (R[at+i] x0 + R[at+3+i] x1) + R[at+6+i] x2``.
    """
    return (R[at] * x0 + R[at + 3] * x1 + R[at + 6] * x2,
            R[at + 1] * x0 + R[at + 4] * x1 + R[at + 7] * x2,
            R[at + 2] * x0 + R[at + 5] * x1 + R[at + 8] * x2)


@inline
def add_rot_t_vec(b0, b1, b2, R, x0, x1, x2):
    """``y = b + R^T x``, evaluated ``y_i = ((b_i + R[i] x0) + R[3+i] x1) + R[6+i] x2``."""
    return (b0 + R[0] * x0 + R[3] * x1 + R[6] * x2,
            b1 + R[1] * x0 + R[4] * x1 + R[7] * x2,
            b2 + R[2] * x0 + R[5] * x1 + R[8] * x2)


@inline
def cross(a0, a1, a2, b0, b1, b2):
    """``a x b = (a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0)``."""
    return (a1 * b2 - a2 * b1,
            a2 * b0 - a0 * b2,
            a0 * b1 - a1 * b0)


@inline
def gyroscopic(J, w0, w1, w2):
    """``Omega x (J Omega)`` for a (3, 3) inertia ``J``: ``cross(Omega, mat3_vec(J, Omega))``."""
    h0, h1, h2 = mat3_vec(J, w0, w1, w2)
    return cross(w0, w1, w2, h0, h1, h2)


#: the row-major rotation ``project_to_so3`` works on: ``x[6:15]``
PROJECTED_R = slice(6, 15)


@kernel
def project_to_so3(x):
    """One Newton step back onto SO(3): ``R <- 1.5 R - 0.5 R R^T R`` (MODEL.md S3), in place on
    ``x[PROJECTED_R]``, where the plant keeps its attitude and the estimator its estimate."""
    # M = R R^T (symmetric), then R <- 1.5 R - 0.5 M R
    m00 = x[6] * x[6] + x[7] * x[7] + x[8] * x[8]
    m11 = x[9] * x[9] + x[10] * x[10] + x[11] * x[11]
    m22 = x[12] * x[12] + x[13] * x[13] + x[14] * x[14]
    m01 = x[6] * x[9] + x[7] * x[10] + x[8] * x[11]
    m02 = x[6] * x[12] + x[7] * x[13] + x[8] * x[14]
    m12 = x[9] * x[12] + x[10] * x[13] + x[11] * x[14]
    for j in range(3):
        a, b, c = x[6 + j], x[9 + j], x[12 + j]
        x[6 + j] = 1.5 * a - 0.5 * (m00 * a + m01 * b + m02 * c)
        x[9 + j] = 1.5 * b - 0.5 * (m01 * a + m11 * b + m12 * c)
        x[12 + j] = 1.5 * c - 0.5 * (m02 * a + m12 * b + m22 * c)

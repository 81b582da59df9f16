// SPDX-License-Identifier: MIT
// The gamma law 4 wide (sphere_gamma_avx2.h). Compiled with -mavx2 (no FMA) and called only
// after a run-time check. Lane l of every register is pair (or candidate) 4 g + l.
#include "sim/sphere_gamma_avx2.h"

#include <immintrin.h>

namespace pilelab::sim {
namespace {

using V = __m256d;

[[gnu::always_inline]] inline V load3(const double* p) {
    // x, y, z and a zero: a masked load does not touch (or fault on) the fourth double
    return _mm256_maskload_pd(p, _mm256_setr_epi64x(-1, -1, -1, 0));
}

/// Rows r0..r3 (x, y, z, *) to columns X, Y, Z.
[[gnu::always_inline]] inline void to_columns(V r0, V r1, V r2, V r3, V& X, V& Y, V& Z) {
    const V t0 = _mm256_unpacklo_pd(r0, r1); // r0x r1x r0z r1z
    const V t1 = _mm256_unpackhi_pd(r0, r1); // r0y r1y r0w r1w
    const V t2 = _mm256_unpacklo_pd(r2, r3);
    const V t3 = _mm256_unpackhi_pd(r2, r3);
    X = _mm256_permute2f128_pd(t0, t2, 0x20);
    Y = _mm256_permute2f128_pd(t1, t3, 0x20);
    Z = _mm256_permute2f128_pd(t0, t2, 0x31);
}

/// Rows r0..r3 (a, b, c, d) to columns A, B, C, D.
[[gnu::always_inline]] inline void to_columns4(V r0, V r1, V r2, V r3, V& A, V& B, V& C, V& D) {
    const V t0 = _mm256_unpacklo_pd(r0, r1);
    const V t1 = _mm256_unpackhi_pd(r0, r1);
    const V t2 = _mm256_unpacklo_pd(r2, r3);
    const V t3 = _mm256_unpackhi_pd(r2, r3);
    A = _mm256_permute2f128_pd(t0, t2, 0x20);
    B = _mm256_permute2f128_pd(t1, t3, 0x20);
    C = _mm256_permute2f128_pd(t0, t2, 0x31);
    D = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/// Columns X, Y, Z, W to rows (x, y, z, w) of lanes 0..3.
[[gnu::always_inline]] inline void to_rows(V X, V Y, V Z, V W, V out[4]) {
    const V t0 = _mm256_unpacklo_pd(X, Y); // X0 Y0 X2 Y2
    const V t1 = _mm256_unpackhi_pd(X, Y); // X1 Y1 X3 Y3
    const V t2 = _mm256_unpacklo_pd(Z, W);
    const V t3 = _mm256_unpackhi_pd(Z, W);
    out[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
    out[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
    out[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
    out[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

[[gnu::always_inline]] inline V add(V a, V b) {
    return _mm256_add_pd(a, b);
}
[[gnu::always_inline]] inline V sub(V a, V b) {
    return _mm256_sub_pd(a, b);
}
[[gnu::always_inline]] inline V mul(V a, V b) {
    return _mm256_mul_pd(a, b);
}
/// (ax bx + ay by) + az bz: Eigen's order for a Vec3 dot product (and squaredNorm)
[[gnu::always_inline]] inline V dot(V ax, V ay, V az, V bx, V by, V bz) {
    return add(add(mul(ax, bx), mul(ay, by)), mul(az, bz));
}

} // namespace

namespace {

/// No force: clear pair k's history and its slot, once.
[[gnu::always_inline]] inline void no_force(const GammaBlock& b, std::uint32_t k) {
    if (!b.active[k]) return;
    _mm_storeu_pd(b.xi + 3 * k, _mm_setzero_pd());
    b.xi[3 * k + 2] = 0.0;
    b.fn[k] = 0.0;
    b.active[k] = 0;
    double* sl = b.slot + 8 * static_cast<std::size_t>(b.rev_slot[k]);
    _mm256_store_pd(sl, _mm256_setzero_pd());
    _mm256_store_pd(sl + 4, _mm256_setzero_pd());
}

/// pshufb patterns that move the 32-bit lanes set in a 4-bit mask to the front
struct PackTable {
    alignas(16) std::uint8_t p[16][16];
    constexpr PackTable() : p{} {
        for (int mask = 0; mask < 16; ++mask) {
            int out = 0;
            for (int l = 0; l < 4; ++l)
                if (mask >> l & 1) {
                    for (int c = 0; c < 4; ++c)
                        p[mask][4 * out + c] = static_cast<std::uint8_t>(4 * l + c);
                    ++out;
                }
            for (int c = 4 * out; c < 16; ++c) p[mask][c] = 0x80;
        }
    }
};
constexpr PackTable pack_table{};

/// The distance test of four pairs: bit l set if pair (a[l], j[l]) may touch, i.e. not
/// |x_a - x_j|^2 >= (r_a + r_j)^2 (the scalar test; a NaN passes, as there).
[[gnu::always_inline]] inline int may_touch(const double* x, const double* r,
                                            const std::uint32_t* a, const std::uint32_t* j) {
    V xax, xay, xaz, xjx, xjy, xjz;
    to_columns(load3(x + 3 * a[0]), load3(x + 3 * a[1]), load3(x + 3 * a[2]), load3(x + 3 * a[3]),
               xax, xay, xaz);
    to_columns(load3(x + 3 * j[0]), load3(x + 3 * j[1]), load3(x + 3 * j[2]), load3(x + 3 * j[3]),
               xjx, xjy, xjz);
    const V ra = _mm256_setr_pd(r[a[0]], r[a[1]], r[a[2]], r[a[3]]);
    const V rj = _mm256_setr_pd(r[j[0]], r[j[1]], r[j[2]], r[j[3]]);
    const V dx = sub(xax, xjx), dy = sub(xay, xjy), dz = sub(xaz, xjz);
    const V rsq = dot(dx, dy, dz, dx, dy, dz);
    const V rs = add(ra, rj);
    return _mm256_movemask_pd(_mm256_cmp_pd(rsq, mul(rs, rs), _CMP_NGE_UQ));
}

/// The distance test of the block's pairs, four at a time: the pairs that may touch are listed
/// in cand_k (from row_begin[a0] on, in pair order), the others lose their history and slot.
/// Returns the candidates' count.
std::size_t distance_test(const GammaBlock& in) {
    const GammaBlock b = in; // a local copy: the byte stores below cannot alias it
    const std::uint32_t k0 = b.row_begin[b.a0], k1 = b.row_begin[b.a1];
    std::uint32_t* ck = b.cand_k + k0;
    std::size_t nc = 0;
    std::uint32_t k = k0;
    const __m128i step = _mm_setr_epi32(0, 1, 2, 3);
    for (; k + 4 <= k1; k += 4) {
        const int pass = may_touch(b.x, b.r, b.first + k, b.second + k);
        // k..k+3 packed to the pairs that pass, stored at once
        const __m128i idx = _mm_add_epi32(_mm_set1_epi32(static_cast<int>(k)), step);
        const __m128i sel = _mm_load_si128(reinterpret_cast<const __m128i*>(pack_table.p[pass]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(ck + nc), _mm_shuffle_epi8(idx, sel));
        nc += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(pass)));
        if (pass == 0xf) continue;
        std::uint32_t act; // the four pairs' flags: clear only those with history
        __builtin_memcpy(&act, b.active + k, 4);
        for (int l = 0; l < 4; ++l)
            if (!(pass >> l & 1) && (act >> (8 * l) & 0xff))
                no_force(b, k + static_cast<std::uint32_t>(l));
    }
    if (k < k1) { // the last 1-3 pairs; unused lanes repeat the last pair
        std::uint32_t a[4], j[4];
        for (std::uint32_t l = 0; l < 4; ++l) {
            const std::uint32_t kl = k + l < k1 ? k + l : k1 - 1;
            a[l] = b.first[kl];
            j[l] = b.second[kl];
        }
        const int pass = may_touch(b.x, b.r, a, j);
        for (std::uint32_t l = 0; k + l < k1; ++l) {
            if (pass >> l & 1)
                ck[nc++] = k + l;
            else
                no_force(b, k + l);
        }
    }
    return nc;
}

} // namespace

void sphere_gamma_avx2(GammaBlock& io) {
    const GammaBlock b = io; // a local copy: the byte stores below cannot alias it
    const std::size_t mobile_end = b.a1 < b.n_mobile ? b.a1 : b.n_mobile;
    for (std::size_t a = b.a0; a < mobile_end; ++a) { // the rows' sums start at +0
        _mm256_store_pd(b.row + 8 * a, _mm256_setzero_pd());
        _mm256_store_pd(b.row + 8 * a + 4, _mm256_setzero_pd());
    }
    const std::size_t n_cand = distance_test(b);
    const std::uint32_t* cand_k = b.cand_k + b.row_begin[b.a0];
    const V kn = _mm256_set1_pd(b.kn), kt = _mm256_set1_pd(b.kt), dt = _mm256_set1_pd(b.dt);
    const V zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5), one = _mm256_set1_pd(1.0);
    const V sign = _mm256_set1_pd(-0.0);
    V max_ov = _mm256_set1_pd(b.max_ov), max_wall_ov = _mm256_set1_pd(b.max_wall_ov);
    const std::uint32_t n_mobile = static_cast<std::uint32_t>(b.n_mobile);
    const double* x = b.x;
    const double* v = b.v;
    const double* w = b.w;
    const double* r = b.r;
    for (std::size_t g = 0; g < n_cand; g += 4) {
        const std::size_t m = n_cand - g < 4 ? n_cand - g : 4; // lanes in use
        std::uint32_t k[4], a[4], j[4];
        if (m == 4) {
            for (std::size_t l = 0; l < 4; ++l) k[l] = cand_k[g + l];
        } else {
            for (std::size_t l = 0; l < 4; ++l) k[l] = cand_k[g + (l < m ? l : 0)]; // repeat lane 0
        }
        for (std::size_t l = 0; l < 4; ++l) {
            a[l] = b.first[k[l]];
            j[l] = b.second[k[l]];
        }
        V xax, xay, xaz, xjx, xjy, xjz;
        to_columns(load3(x + 3 * a[0]), load3(x + 3 * a[1]), load3(x + 3 * a[2]),
                   load3(x + 3 * a[3]), xax, xay, xaz);
        to_columns(load3(x + 3 * j[0]), load3(x + 3 * j[1]), load3(x + 3 * j[2]),
                   load3(x + 3 * j[3]), xjx, xjy, xjz);
        const V ra = _mm256_setr_pd(r[a[0]], r[a[1]], r[a[2]], r[a[3]]);
        const V rj = _mm256_setr_pd(r[j[0]], r[j[1]], r[j[2]], r[j[3]]);
        // the contact point: normal, overlap, lever arms along the normal
        const V dx = sub(xax, xjx), dy = sub(xay, xjy), dz = sub(xaz, xjz);
        const V rsq = dot(dx, dy, dz, dx, dy, dz);
        const V rs = add(ra, rj);
        const V dist = _mm256_sqrt_pd(rsq);
        const V inv = _mm256_div_pd(one, dist);
        const V nx = mul(dx, inv), ny = mul(dy, inv), nz = mul(dz, inv);
        const V delta = sub(rs, dist);
        // the scalar law's tests: no force when delta <= 0 (a NaN goes on, as there)
        const V touch = _mm256_cmp_pd(delta, zero, _CMP_NLE_UQ);
        const V overlap = _mm256_cmp_pd(delta, zero, _CMP_GT_OQ);
        const V dpos = _mm256_and_pd(overlap, delta); // delta > 0 ? delta : +0
        const V ai = b.full_lever ? ra : sub(ra, mul(half, dpos));
        const V aj = b.full_lever ? rj : sub(rj, mul(half, dpos));
        V vrx, vry, vrz; // va - vj + n x (ai wa + aj wj)
        {
            V wax, way, waz, wjx, wjy, wjz;
            to_columns(load3(w + 3 * a[0]), load3(w + 3 * a[1]), load3(w + 3 * a[2]),
                       load3(w + 3 * a[3]), wax, way, waz);
            to_columns(load3(w + 3 * j[0]), load3(w + 3 * j[1]), load3(w + 3 * j[2]),
                       load3(w + 3 * j[3]), wjx, wjy, wjz);
            const V ux = add(mul(ai, wax), mul(aj, wjx));
            const V uy = add(mul(ai, way), mul(aj, wjy));
            const V uz = add(mul(ai, waz), mul(aj, wjz));
            V vax, vay, vaz, vjx, vjy, vjz;
            to_columns(load3(v + 3 * a[0]), load3(v + 3 * a[1]), load3(v + 3 * a[2]),
                       load3(v + 3 * a[3]), vax, vay, vaz);
            to_columns(load3(v + 3 * j[0]), load3(v + 3 * j[1]), load3(v + 3 * j[2]),
                       load3(v + 3 * j[3]), vjx, vjy, vjz);
            vrx = add(sub(vax, vjx), sub(mul(ny, uz), mul(nz, uy)));
            vry = add(sub(vay, vjy), sub(mul(nz, ux), mul(nx, uz)));
            vrz = add(sub(vaz, vjz), sub(mul(nx, uy), mul(ny, ux)));
        }
        V c_n, c_t, mu;
        {
            V m_eff;
            const double* pc = b.pair_const;
            to_columns4(_mm256_loadu_pd(pc + 4 * k[0]), _mm256_loadu_pd(pc + 4 * k[1]),
                        _mm256_loadu_pd(pc + 4 * k[2]), _mm256_loadu_pd(pc + 4 * k[3]), m_eff, c_n,
                        c_t, mu);
        }
        // ContactLaw<gamma>::force
        const V vn = dot(vrx, vry, vrz, nx, ny, nz);
        const V vtx = sub(vrx, mul(vn, nx)), vty = sub(vry, mul(vn, ny)),
                vtz = sub(vrz, mul(vn, nz));
        const V fn = sub(mul(kn, delta), mul(c_n, vn));
        const V cap = mul(mu, _mm256_andnot_pd(sign, fn));
        // tangential_force_gamma
        V xix, xiy, xiz;
        to_columns(load3(b.xi + 3 * k[0]), load3(b.xi + 3 * k[1]), load3(b.xi + 3 * k[2]),
                   load3(b.xi + 3 * k[3]), xix, xiy, xiz);
        xix = add(xix, mul(vtx, dt));
        xiy = add(xiy, mul(vty, dt));
        xiz = add(xiz, mul(vtz, dt));
        const V had = _mm256_cmp_pd(dot(xix, xiy, xiz, xix, xiy, xiz), zero, _CMP_NEQ_UQ);
        const V xn = dot(xix, xiy, xiz, nx, ny, nz);
        xix = sub(xix, mul(xn, nx));
        xiy = sub(xiy, mul(xn, ny));
        xiz = sub(xiz, mul(xn, nz));
        V ftx = _mm256_xor_pd(sign, add(mul(kt, xix), mul(c_t, vtx)));
        V fty = _mm256_xor_pd(sign, add(mul(kt, xiy), mul(c_t, vty)));
        V ftz = _mm256_xor_pd(sign, add(mul(kt, xiz), mul(c_t, vtz)));
        const V f2 = dot(ftx, fty, ftz, ftx, fty, ftz);
        const V over = _mm256_cmp_pd(f2, mul(cap, cap), _CMP_GT_OQ);
        if (_mm256_movemask_pd(over) != 0) { // on the Coulomb cap
            const V s = _mm256_div_pd(cap, _mm256_sqrt_pd(f2));
            const V q = _mm256_div_pd(c_t, kt);
            const V dvx = mul(q, vtx), dvy = mul(q, vty), dvz = mul(q, vtz);
            const V slide = _mm256_and_pd(over, had);
            xix = _mm256_blendv_pd(xix, sub(mul(s, add(xix, dvx)), dvx), slide);
            xiy = _mm256_blendv_pd(xiy, sub(mul(s, add(xiy, dvy)), dvy), slide);
            xiz = _mm256_blendv_pd(xiz, sub(mul(s, add(xiz, dvz)), dvz), slide);
            ftx = _mm256_blendv_pd(ftx, _mm256_and_pd(had, mul(ftx, s)), over);
            fty = _mm256_blendv_pd(fty, _mm256_and_pd(had, mul(fty, s)), over);
            ftz = _mm256_blendv_pd(ftz, _mm256_and_pd(had, mul(ftz, s)), over);
        }
        // force on a, torques a_a g on a and a_j g on j with g = -(n x F_t)
        const V Fx = add(mul(fn, nx), ftx), Fy = add(mul(fn, ny), fty), Fz = add(mul(fn, nz), ftz);
        const V gx = _mm256_xor_pd(sign, sub(mul(ny, ftz), mul(nz, fty)));
        const V gy = _mm256_xor_pd(sign, sub(mul(nz, ftx), mul(nx, ftz)));
        const V gz = _mm256_xor_pd(sign, sub(mul(nx, fty), mul(ny, ftx)));
        V F[4], TA[4], TJ[4], XI[4];
        to_rows(Fx, Fy, Fz, zero, F);
        to_rows(mul(ai, gx), mul(ai, gy), mul(ai, gz), zero, TA);
        to_rows(mul(aj, gx), mul(aj, gy), mul(aj, gz), zero, TJ);
        to_rows(xix, xiy, xiz, zero, XI);
        // largest overlaps: a lane of a fixed grain's pair counts as a wall overlap; lanes
        // without overlap add dpos = 0 and unused lanes repeat lane 0, which changes no maximum
        {
            const __m128i last_mobile = _mm_set1_epi32(static_cast<int>(n_mobile) - 1);
            const __m128i wa =
                _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a)), last_mobile);
            const __m128i wj =
                _mm_cmpgt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(j)), last_mobile);
            const V wall = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_or_si128(wa, wj)));
            max_wall_ov = _mm256_max_pd(_mm256_and_pd(wall, dpos), max_wall_ov);
            max_ov = _mm256_max_pd(_mm256_andnot_pd(wall, dpos), max_ov);
        }
        alignas(32) double fnl[4];
        _mm256_store_pd(fnl, fn);
        const int touching = _mm256_movemask_pd(touch);
        const int overlapping = _mm256_movemask_pd(overlap);
        auto put = [&](std::size_t l, std::uint8_t flag) { // lane l's force and history
            const std::uint32_t kl = k[l];
            double* xo = b.xi + 3 * kl;
            _mm_storeu_pd(xo, _mm256_castpd256_pd128(XI[l]));
            _mm_store_sd(xo + 2, _mm256_extractf128_pd(XI[l], 1));
            b.fn[kl] = fnl[l];
            b.active[kl] = flag;
            double* sl = b.slot + 8 * static_cast<std::size_t>(b.rev_slot[kl]);
            _mm256_store_pd(sl, F[l]);
            _mm256_store_pd(sl + 4, TJ[l]);
            if (a[l] < n_mobile) { // a fixed grain's sums are not used
                double* ro = b.row + 8 * static_cast<std::size_t>(a[l]);
                _mm256_store_pd(ro, add(_mm256_load_pd(ro), F[l]));
                _mm256_store_pd(ro + 4, add(_mm256_load_pd(ro + 4), TA[l]));
            }
        };
        if (m == 4 && (touching & overlapping) == 0xf) { // the common case: four overlaps
            put(0, 2);
            put(1, 2);
            put(2, 2);
            put(3, 2);
            continue;
        }
        for (std::size_t l = 0; l < m; ++l) {
            if (!(touching >> l & 1))
                no_force(b, k[l]);
            else
                put(l, overlapping >> l & 1 ? 2 : 1);
        }
    }
    alignas(32) double o[4], ow[4];
    _mm256_store_pd(o, max_ov);
    _mm256_store_pd(ow, max_wall_ov);
    io.max_ov = o[0];
    io.max_wall_ov = ow[0];
}

void sphere_sums_avx2(const double* slot, const double* row, const std::uint32_t* rev_begin,
                      std::size_t i0, std::size_t i1, double* out) {
    for (std::size_t i = i0; i < i1; ++i) {
        V f = _mm256_setzero_pd(), t = _mm256_setzero_pd();
        for (std::uint32_t sl = rev_begin[i]; sl < rev_begin[i + 1]; ++sl) {
            f = sub(f, _mm256_load_pd(slot + 8 * static_cast<std::size_t>(sl)));
            t = add(t, _mm256_load_pd(slot + 8 * static_cast<std::size_t>(sl) + 4));
        }
        f = add(f, _mm256_load_pd(row + 8 * i));
        t = add(t, _mm256_load_pd(row + 8 * i + 4));
        _mm256_store_pd(out + 8 * (i - i0), f);
        _mm256_store_pd(out + 8 * (i - i0) + 4, t);
    }
}

} // namespace pilelab::sim

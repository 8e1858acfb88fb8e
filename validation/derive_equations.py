#!/usr/bin/env python3
"""Independent symbolic derivation of the nominal 3-DOF deployment equations.

Reference: Yu. M. Zabolotnov, "Control of the Deployment of an Orbital Tether
System", section "MODEL FOR CONSTRUCTING NOMINAL PROGRAMS", eqs (1)-(22).

The script derives, from the Lagrangian and without using the paper's closed
forms, the equations of motion for q = (L, theta, beta), checks every step
symbolically (expand; exact normal form modulo sin^2 + cos^2 = 1 with every
coefficient cancelled; sympy.simplify / trigsimp, which is additionally
required for the main results) and numerically (random rational points,
80-digit floats), and writes the step-by-step derivation to
``derivation.md`` next to this file.

Only sympy and the standard library are used.  Exit status is non-zero if any
check fails.

Run:  python3 validation/derive_equations.py
"""

import os
import random
import sys
import time

import sympy as sp

START = time.perf_counter()
HERE = os.path.dirname(os.path.abspath(__file__))
OUT_MD = os.path.join(HERE, "derivation.md")

# ---------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------
t = sp.Symbol("t", real=True)
m10 = sp.Symbol("m_1^0", positive=True)   # initial mass of body 1 (releases tether)
m2 = sp.Symbol("m_2", positive=True)
rho = sp.Symbol("rho", positive=True)     # linear density
Om = sp.Symbol("Omega", positive=True)    # orbital rate of C
K = sp.Symbol("K", positive=True)         # gravitational parameter
Rc = sp.Symbol("R_c", positive=True)      # orbit radius of C
Fn = sp.Symbol("F_n", real=True)          # nominal tension
s = sp.Symbol("s", real=True)             # arc length from body 2 (material coordinate)
eps = sp.Symbol("epsilon", positive=True) # book-keeping parameter |r|/R_c
lam = sp.Symbol("lambda", real=True)      # rate-scaling parameter

L, th, be = sp.symbols("L theta beta", real=True)
Ld, thd, bed = sp.symbols("Ldot thetadot betadot", real=True)
Ldd, thdd, bedd = sp.symbols("Lddot thetaddot betaddot", real=True)
Q_ = [L, th, be]
QD = [Ld, thd, bed]
QDD = [Ldd, thdd, bedd]

# generalized coordinates as functions of time (used for all time derivatives)
Lf = sp.Function("L", real=True)(t)
thf = sp.Function("theta", real=True)(t)
bef = sp.Function("beta", real=True)(t)


def to_sym(expr):
    """Replace L(t), theta(t), beta(t) and their derivatives by plain symbols."""
    rep2 = {Lf.diff(t, 2): Ldd, thf.diff(t, 2): thdd, bef.diff(t, 2): bedd}
    rep1 = {Lf.diff(t): Ld, thf.diff(t): thd, bef.diff(t): bed}
    rep0 = {Lf: L, thf: th, bef: be}
    f = lambda e: sp.sympify(e).subs(rep2).subs(rep1).subs(rep0)
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(f)
    return f(expr)


def to_fun(expr):
    rep = {L: Lf, th: thf, be: bef}
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: e.subs(rep))
    return sp.sympify(expr).subs(rep)


def ddt(expr):
    """Total time derivative of an expression in (q, qdot) symbols."""
    return sum(sp.diff(expr, qi) * qdi for qi, qdi in zip(Q_, QD)) + sum(
        sp.diff(expr, qdi) * qddi for qdi, qddi in zip(QD, QDD))


def int_s(expr):
    """int_0^L expr ds for an integrand polynomial in s (exact, term by term)."""
    P = sp.Poly(sp.expand(expr), s).integrate().as_expr()
    return sp.expand(P.subs(s, L) - P.subs(s, 0))


def dot(a, b):
    return (a.T * b)[0, 0]


# ---------------------------------------------------------------------------
# Checking machinery
# ---------------------------------------------------------------------------
CHECKS = []   # (name, ok, method, numeric_max)
RNG = random.Random(20240611)
ANGLES = {th, be}


def trig_poly_zero(expr):
    """Exact zero test: after expand_trig, every sin(a), cos(a) is replaced by
    new symbols s_a, c_a; the numerator of the resulting rational function is
    reduced modulo {s_a^2 + c_a^2 - 1} (a Groebner basis, since the leading
    terms s_a^2 are pairwise coprime).  Remainder 0 <=> identity."""
    try:
        e = sp.sympify(expr).replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a))
        e = e.replace(sp.cot, lambda a: sp.cos(a) / sp.sin(a))
        e = sp.expand_trig(sp.expand(e))
        args = sorted({f.args[0] for f in e.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
        rep, G, S, C = {}, [], [], []
        for k, a in enumerate(args):
            sa, ca = sp.Symbol(f"_s{k}"), sp.Symbol(f"_c{k}")
            rep[sp.sin(a)] = sa
            rep[sp.cos(a)] = ca
            G.append(sa ** 2 + ca ** 2 - 1)
            S.append(sa)
            C.append(ca)
        e = e.xreplace(rep)
        if e.atoms(sp.Function):
            return False
        num, _den = sp.fraction(sp.together(e))
        num = sp.expand(num)
        if num == 0:
            return True
        if not G:
            return False
        others = sorted(num.free_symbols - set(S) - set(C), key=str)
        _, r = sp.reduced(num, G, *S, *C, *others, order="lex")
        return sp.expand(r) == 0
    except sp.PolynomialError:
        return False


def _trig_symbols(expr):
    e = sp.sympify(expr).replace(sp.tan, lambda a: sp.sin(a) / sp.cos(a))
    e = e.replace(sp.cot, lambda a: sp.cos(a) / sp.sin(a))
    e = sp.expand_trig(sp.expand(e))
    args = sorted({f.args[0] for f in e.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
    rep, S, C = {}, [], []
    for k, a in enumerate(args):
        sa, ca = sp.Symbol(f"_s{k}"), sp.Symbol(f"_c{k}")
        rep[sp.sin(a)] = sa
        rep[sp.cos(a)] = ca
        S.append(sa)
        C.append(ca)
    return sp.expand(e.xreplace(rep)), S, C


def trig_normal_zero(expr):
    """Fast exact zero test.  After expand_trig and sin(a)->s_a, cos(a)->c_a,
    every term is (coefficient free of s, c and the rates) x (monomial).  The
    ring Q[s, c, 1/c]/(s^2 + c^2 - 1) has the unique normal form A + B s with
    A, B Laurent polynomials in c, obtained by s^2 -> 1 - c^2; the expression
    is zero iff the coefficient of every normal-form monomial cancels to 0.
    Returns True, or None if the expression is outside this class / not zero."""
    e, S, C = _trig_symbols(expr)
    if e == 0:
        return True
    gens = S + C + [g for g in RATES if e.has(g)]
    gset = set(gens)
    acc = {}
    for term in sp.Add.make_args(e):
        coeff, gp = term.as_independent(*gens, as_Add=False)
        poly = sp.Integer(1)
        for g, k in gp.as_powers_dict().items():
            if g == 1:
                continue
            if g not in gset or not k.is_Integer or (g in S and k < 0):
                return None
            if g in S and k >= 2:
                poly *= g ** (k % 2) * (1 - C[S.index(g)] ** 2) ** (k // 2)
            else:
                poly *= g ** k
        for t2 in sp.Add.make_args(sp.expand(poly)):
            c2, mono = t2.as_independent(*gens, as_Add=False)
            acc.setdefault(mono, []).append(coeff * c2)
    for cs in acc.values():
        if sp.cancel(sp.Add(*cs)) != 0:
            return None
    return True


def rand_point(free):
    vals = {}
    for v in free:
        if v in ANGLES:
            vals[v] = sp.Rational(RNG.randint(-1400, 1400), 1000)
        elif v in (Ld, thd, bed, Ldd, thdd, bedd, Fn, t, s, lam):
            vals[v] = sp.Rational(RNG.randint(-2000, 2000), 1000)
        else:  # masses, lengths, rates, constants: positive
            vals[v] = sp.Rational(RNG.randint(200, 3000), 1000)
    return vals


def num_eval(expr, n=4):
    """Largest |expr| at n random rational points (60 significant digits)."""
    expr = sp.sympify(expr)
    free = sorted(expr.free_symbols, key=str)
    worst = sp.Float(0)
    got = 0
    tries = 0
    while got < n and tries < 5 * n:
        tries += 1
        pt = {k: sp.Float(v, 80) for k, v in rand_point(free).items()}
        val = sp.N(expr.xreplace(pt), 60)
        if not val.is_finite:
            continue
        got += 1
        worst = max(worst, abs(val))
    return worst


def is_zero(expr):
    """Return the method that proved expr == 0, or None."""
    expr = sp.sympify(expr)
    if expr == 0:
        return "trivial"
    if sp.expand(expr) == 0:
        return "expand"
    if trig_normal_zero(expr):
        return "reduction"
    if trig_poly_zero(expr):
        return "reduction"
    if sp.simplify(expr) == 0:
        return "simplify"
    if sp.trigsimp(sp.simplify(sp.expand(expr))) == 0:
        return "trigsimp"
    return None


RATES = (Ld, thd, bed, Ldd, thdd, bedd, Fn)


def simplify_zero(expr):
    """sympy.simplify (then trigsimp) of expr must give 0.  If expr is a
    polynomial in the rates (and F_n), each coefficient is simplified
    separately, which is equivalent and much faster."""
    e = sp.expand(expr)
    gens = [g for g in RATES if e.has(g)]
    try:
        coeffs = sp.Poly(e, *gens).coeffs() if gens else [e]
    except sp.PolynomialError:
        coeffs = [e]
    for c in coeffs:
        z = sp.simplify(c)
        if z != 0 and sp.trigsimp(z) != 0:
            return False
    return True


def check_zero(name, expr, strong=False):
    """Assert expr == 0 symbolically AND numerically; record the result.
    With strong=True, sympy.simplify (then trigsimp) must also return 0."""
    t_start = time.perf_counter()
    if isinstance(expr, sp.MatrixBase):
        methods = [is_zero(e) for e in expr]
        method = None if None in methods else ", ".join(sorted(set(methods)))
        nerr = max([num_eval(e) for e in expr] + [sp.Float(0)])
    else:
        method = is_zero(expr)
        nerr = num_eval(expr)
        if strong and method not in (None, "trivial", "expand", "simplify", "trigsimp"):
            method = (method + " + simplify") if simplify_zero(expr) else None
    ok = method is not None and nerr < sp.Float("1e-40")
    CHECKS.append((name, ok, method or "FAILED", nerr))
    print(("PASS " if ok else "FAIL ") + name + "  [" + str(method) + f", num {float(nerr):.1e}]"
          + f" ({time.perf_counter() - t_start:.2f} s, total {time.perf_counter() - START:.1f} s)")
    return ok


def check_nonzero(name, expr):
    """Assert that a printed (paper) form really differs from the derivation."""
    # a value far from zero at a random point, evaluated to 60 digits, is a
    # rigorous proof of non-identity; no symbolic simplification is needed.
    nerr = num_eval(expr)
    ok = nerr > sp.Float("1e-10")
    CHECKS.append((name + " (expected to be NON-zero)", ok, "differs" if ok else "FAILED: equal", nerr))
    print(("PASS " if ok else "FAIL ") + name + f" is non-zero [num {float(nerr):.1e}]")
    return ok


# ---------------------------------------------------------------------------
# Markdown helpers
# ---------------------------------------------------------------------------
MD = []


def md(text=""):
    MD.append(text)


def eq(latex):
    MD.append("$$\n" + latex + "\n$$")


def lx(expr):
    return sp.latex(expr)


def status(name):
    for n, ok, meth, nerr in CHECKS[::-1]:
        if n.startswith(name):
            return ("**verified** (" + meth + f"; numeric residual {float(nerr):.0e})") if ok else "**FAILED**"
    return "?"


# ---------------------------------------------------------------------------
# 1. Geometry
# ---------------------------------------------------------------------------
print("== 1. Geometry  (t = %.1f s)" % (time.perf_counter() - START))
M = m10 + m2
m1 = m10 - rho * L
D1 = L * (m2 + rho * L / 2) / M      # distance C -> body 1
D2 = L * (m10 - rho * L / 2) / M     # distance C -> body 2
Dl = L / 2 - D1                      # paper's Delta (12): C -> tether midpoint toward body 2

e = sp.Matrix([sp.cos(th) * sp.cos(be), sp.sin(th), sp.cos(th) * sp.sin(be)])
xhat = sp.Matrix([1, 0, 0])
yhat = sp.Matrix([0, 1, 0])
zhat = sp.Matrix([0, 0, 1])

check_zero("|e| = 1", dot(e, e) - 1)
check_zero("Delta1 + Delta2 = L", D1 + D2 - L)
cm_sum = m1 * D1 - m2 * D2 + rho * int_s(s - D2)
check_zero("centre of mass: m1*Delta1 - m2*Delta2 + rho*int_0^L (s-Delta2) ds = 0", cm_sum)
check_zero("Delta (12) = L/2 - Delta1 = (m10-m2-rho L)L/(2M)", Dl - (m10 - m2 - rho * L) * L / (2 * M))
check_zero("Delta1' (13) = (m2 + rho L)/M L'", sp.diff(D1, L) - (m2 + rho * L) / M)
check_zero("Delta2' (13) = (m10 - rho L)/M L'", sp.diff(D2, L) - (m10 - rho * L) / M)
check_zero("total mass m1 + m2 + rho L = M (constant)", m1 + m2 + rho * L - M)

# printed eq (3): r1 = Rc - (m1 - L rho/2)/M dr, r2 = Rc + (m2^0 - L rho/2)/M dr, dr = r2 - r1
# consistency requires coef(r2) + coef(r1) = 1
c3_printed = (m1 - L * rho / 2) / M + (m2 - L * rho / 2) / M
c3_derived = D1 / L + D2 / L
check_zero("coefficients (m2 + L rho/2)/M + (m10 - L rho/2)/M = 1 (corrected (3))", c3_derived - 1)
check_nonzero("printed (3): (m1 - L rho/2)/M + (m2 - L rho/2)/M - 1", c3_printed - 1)

# positions relative to C (orbital frame components)
r1 = D1 * e
r2 = -D2 * e
rs = r2 + s * e                   # material point at arc distance s from body 2

# ---------------------------------------------------------------------------
# 2. Velocities by differentiation in time
# ---------------------------------------------------------------------------
print("== 2. Velocities by differentiation in time  (t = %.1f s)" % (time.perf_counter() - START))
def v_inertial_rel(r_sym):
    """Inertial velocity of a relative position given in the rotating orbital
    frame: d/dt (in the rotating frame) + Omega z x r.  s is held fixed
    (material point)."""
    rf = to_fun(r_sym)
    return to_sym(rf.diff(t) + Om * zhat.cross(rf))


edot = v_inertial_rel(e)
v1 = v_inertial_rel(r1)
v2 = v_inertial_rel(r2)
vs = v_inertial_rel(rs)

check_zero("e . de/dt = 0", dot(e, edot))
check_zero("v1 = Delta1' e + Delta1 de/dt", v1 - (sp.diff(D1, L) * Ld * e + D1 * edot))
check_zero("v2 = -Delta2' e - Delta2 de/dt", v2 - (-sp.diff(D2, L) * Ld * e - D2 * edot))
check_zero("v(s) = v2 + s de/dt (material point)", vs - (v2 + s * edot))

# Cross-check against fully inertial coordinates: X = Rz(Omega t) (Rc xhat + r)
u = Om * t
Rz = sp.Matrix([[sp.cos(u), -sp.sin(u), 0], [sp.sin(u), sp.cos(u), 0], [0, 0, 1]])
X1 = Rz * (Rc * xhat + to_fun(r1))
X1_expected = sp.Matrix([
    (Rc + D1 * sp.cos(th) * sp.cos(be)) * sp.cos(u) - D1 * sp.sin(th) * sp.sin(u),
    (Rc + D1 * sp.cos(th) * sp.cos(be)) * sp.sin(u) + D1 * sp.sin(th) * sp.cos(u),
    D1 * sp.cos(th) * sp.sin(be)])
X2 = Rz * (Rc * xhat + to_fun(r2))
X2_expected = sp.Matrix([
    (Rc - D2 * sp.cos(th) * sp.cos(be)) * sp.cos(u) + D2 * sp.sin(th) * sp.sin(u),
    (Rc - D2 * sp.cos(th) * sp.cos(be)) * sp.sin(u) - D2 * sp.sin(th) * sp.cos(u),
    -D2 * sp.cos(th) * sp.sin(be)])
check_zero("inertial coordinates of body 1 = corrected (5) (with sin theta)", to_sym(X1) - X1_expected)
check_zero("inertial coordinates of body 2 = corrected (6) (with sin theta)", to_sym(X2) - X2_expected)
X1_printed = X1_expected.subs(sp.sin(th), 1)  # printed (5) has D1 sin u / D1 cos u without sin(theta)
Rcvec = sp.Matrix([Rc * sp.cos(u), Rc * sp.sin(u), 0])
check_zero("|X1(corrected) - R_c|^2 = Delta1^2", sp.expand(dot(X1_expected - Rcvec, X1_expected - Rcvec)) - D1 ** 2)
printed5_defect = sp.simplify(dot(X1_printed - Rcvec, X1_printed - Rcvec) - D1 ** 2)
check_nonzero("printed (5): |X1 - R_c|^2 - Delta1^2", printed5_defect)
r1_sq_16 = Rc ** 2 + D1 ** 2 + 2 * D1 * Rc * sp.cos(th) * sp.cos(be)
r2_sq_16 = Rc ** 2 + D2 ** 2 - 2 * D2 * Rc * sp.cos(th) * sp.cos(be)
check_zero("(16): x1^2+y1^2+z1^2 = Rc^2 + Delta1^2 + 2 Delta1 Rc cos th cos be", dot(X1_expected, X1_expected) - r1_sq_16)
check_zero("(16): x2^2+y2^2+z2^2 = Rc^2 + Delta2^2 - 2 Delta2 Rc cos th cos be", dot(X2_expected, X2_expected) - r2_sq_16)
V1_I = to_sym(X1.diff(t))
Vc = Om * Rc * yhat  # inertial velocity of C, orbital-frame components
check_zero("R_z^T dX1/dt = Omega Rc y + v1 (rotating-frame formula)", to_sym(Rz.T) * V1_I - (Vc + v1))

# ---------------------------------------------------------------------------
# 3. Angular velocity of the tether frame; eq (11)
# ---------------------------------------------------------------------------
print("== 3. Angular velocity of the tether frame; eq (11)  (t = %.1f s)" % (time.perf_counter() - START))
yt = sp.Matrix([-sp.sin(th) * sp.cos(be), sp.cos(th), -sp.sin(th) * sp.sin(be)])
zt = sp.Matrix([-sp.sin(be), 0, sp.cos(be)])
R_ot = sp.Matrix.hstack(e, yt, zt)
check_zero("tether frame orthonormal: R^T R = I", R_ot.T * R_ot - sp.eye(3))
check_zero("tether frame right-handed: det R = 1", R_ot.det() - 1)
Ry_m = sp.Matrix([[sp.cos(be), 0, -sp.sin(be)], [0, 1, 0], [sp.sin(be), 0, sp.cos(be)]])  # rotation by -beta about y
Rz_t = sp.Matrix([[sp.cos(th), -sp.sin(th), 0], [sp.sin(th), sp.cos(th), 0], [0, 0, 1]])
check_zero("R_ot = R_y(-beta) R_z(theta)", R_ot - Ry_m * Rz_t)
R_I = Rz * to_fun(R_ot)
W = to_sym(R_I.T * R_I.diff(t))
check_zero("R^T dR/dt is skew-symmetric", W + W.T)
w_x, w_y, w_z = [sp.simplify(x) for x in (W[2, 1], W[0, 2], W[1, 0])]
w11_x = bed * sp.sin(th) - Om * sp.cos(th) * sp.sin(be)
w11_y = bed * sp.cos(th) + Om * sp.sin(th) * sp.sin(be)
w11_z = thd + Om * sp.cos(be)
check_zero("omega_x (this convention) = -(paper (11) omega_sx)", w_x + w11_x)
check_zero("omega_y (this convention) = -(paper (11) omega_sy)", w_y + w11_y)
check_zero("omega_z (this convention) = +(paper (11) omega_sz)", w_z - w11_z)
flipb = {be: -be, bed: -bed, bedd: -bedd}
check_zero("with beta -> -beta (e_z = -cos th sin be, paper's D_beta) omega = paper (11) exactly",
           sp.Matrix([w_x, w_y, w_z]).subs(flipb, simultaneous=True) - sp.Matrix([w11_x, w11_y, w11_z]))
check_zero("de/dt (inertial) = omega x e = omega_z y_t - omega_y z_t", edot - (w_z * yt - w_y * zt))
wsq = w11_y ** 2 + w11_z ** 2
check_zero("|de/dt|^2 = omega_sy^2 + omega_sz^2", dot(edot, edot) - wsq)

# ---------------------------------------------------------------------------
# 4. Kinetic energy
# ---------------------------------------------------------------------------
print("== 4. Kinetic energy  (t = %.1f s)" % (time.perf_counter() - START))
P_rel = m1 * v1 + m2 * v2 + rho * vs.applyfunc(int_s)
check_zero("total relative momentum P = m1 v1 + m2 v2 + rho int v(s) ds = 0", P_rel)

half = sp.Rational(1, 2)
Tt_mat = int_s(half * rho * dot(vs, vs))            # tether, material velocities
T_rel = half * m1 * dot(v1, v1) + half * m2 * dot(v2, v2) + Tt_mat
T_full = (half * m1 * dot(Vc + v1, Vc + v1) + half * m2 * dot(Vc + v2, Vc + v2)
          + int_s(half * rho * dot(Vc + vs, Vc + vs)))
check_zero("T_inertial = M Vc^2/2 + Vc.P + T_rel (identity)", T_full - (half * M * dot(Vc, Vc) + dot(Vc, P_rel) + T_rel))
check_zero("cross term Vc.P = 0", dot(Vc, P_rel))

Me = (m10 - rho * L) * (m2 + rho * L) / M
Je = L ** 2 * (12 * m10 * m2 - 8 * L * rho * m2 + 4 * L * rho * m10 - 3 * L ** 2 * rho ** 2) / (12 * M)
ve = (m10 - rho * L) * (m2 + rho * L / 2) / M
Re_der = half * sp.diff(Me, L) * Ld ** 2

T_transl = half * m1 * (sp.diff(D1, L) * Ld) ** 2 + half * m2 * (sp.diff(D2, L) * Ld) ** 2 \
    + half * rho * L * (sp.diff(D2, L) * Ld) ** 2
J_sum = m1 * D1 ** 2 + m2 * D2 ** 2 + rho * int_s((s - D2) ** 2)
check_zero("radial part: m1 Delta1'^2 + (m2 + rho L) Delta2'^2 = M_e L'^2", 2 * T_transl - Me * Ld ** 2)
check_zero("J_e = m1 Delta1^2 + m2 Delta2^2 + rho int (s-Delta2)^2 ds", J_sum - Je)
check_zero("J_e = J_bodies + rho L Delta^2 + rho L^3/12 (parallel axes, eq (15))",
           m1 * D1 ** 2 + m2 * D2 ** 2 + rho * L * Dl ** 2 + rho * L ** 3 / 12 - Je)
T_target = half * Me * Ld ** 2 + half * Je * wsq
check_zero("T_rel = M_e L'^2/2 + J_e (omega_sy^2 + omega_sz^2)/2", T_rel - T_target, strong=True)

# Paper's Koenig construction (7),(8),(14),(15): tether CM at -Delta e,
# V_t(rel) = -V_r e - Delta de/dt, T_t = rho L V_t^2/2 + J_t(w_y^2+w_z^2)/2
for Vr_name, Vr in (("Delta2'", sp.diff(D2, L) * Ld), ("Delta1'", sp.diff(D1, L) * Ld)):
    Vt = -Vr * e - Dl * edot
    Tt_paper = half * rho * L * dot(Vt, Vt) + half * rho * L ** 3 / 12 * wsq
    if Vr_name == "Delta2'":
        check_zero("paper (7),(15) with V_r = Delta2' equals the material tether KE", Tt_paper - Tt_mat)
    else:
        Tt_alt_diff = sp.factor(half * rho * L * (sp.diff(D1, L) ** 2 - sp.diff(D2, L) ** 2) * Ld ** 2)
        check_zero("paper's alternative V_r = Delta1': T_t(alt) - T_t = rho L (Delta1'^2 - Delta2'^2)/2",
                   Tt_paper - Tt_mat - Tt_alt_diff)
        check_nonzero("paper's alternative V_r = Delta1': T_t(alt) - T_t", Tt_alt_diff)
        P_alt_e = m1 * sp.diff(D1, L) - m2 * sp.diff(D2, L) - rho * L * sp.diff(D1, L)  # e-component / L'
        check_zero("paper's alternative V_r = Delta1': P.e/L' = rho L (m1 - m2 - rho L)/M",
                   P_alt_e - rho * L * (m1 - m2 - rho * L) / M)
        check_nonzero("paper's alternative V_r = Delta1': relative momentum P.e", P_alt_e)

# decomposition T = T2 + T1 + T0 in powers of the rates
T_poly = sp.Poly(sp.expand(T_target.subs({Ld: lam * Ld, thd: lam * thd, bed: lam * bed})), lam)
T2 = T_poly.coeff_monomial(lam ** 2)
T1 = T_poly.coeff_monomial(lam)
T0 = T_poly.coeff_monomial(1)
T2_hand = half * Me * Ld ** 2 + half * Je * (thd ** 2 + bed ** 2 * sp.cos(th) ** 2)
T1_hand = Je * Om * (thd * sp.cos(be) + bed * sp.sin(th) * sp.cos(th) * sp.sin(be))
T0_hand = half * Je * Om ** 2 * (sp.cos(be) ** 2 + sp.sin(th) ** 2 * sp.sin(be) ** 2)
check_zero("T2 = M_e L'^2/2 + J_e (theta'^2 + beta'^2 cos^2 theta)/2", T2 - T2_hand)
check_zero("T1 = J_e Omega (theta' cos beta + beta' sin theta cos theta sin beta)", T1 - T1_hand)
check_zero("T0 = J_e Omega^2 (cos^2 beta + sin^2 theta sin^2 beta)/2", T0 - T0_hand)

# ---------------------------------------------------------------------------
# 5. Potential energy, second order in |r|/R_c
# ---------------------------------------------------------------------------
print("== 5. Potential energy, second order in |r|/R_c  (t = %.1f s)" % (time.perf_counter() - START))
def inv_dist_series(r):
    """1/|Rc xhat + eps r| to O(eps^2)."""
    f = 1 / sp.sqrt((Rc + eps * r[0]) ** 2 + eps ** 2 * (r[1] ** 2 + r[2] ** 2))
    f1 = sp.diff(f, eps)
    f2 = sp.diff(f1, eps)
    c = [f.subs(eps, 0), f1.subs(eps, 0), f2.subs(eps, 0) / 2]   # Taylor coefficients
    return sp.expand(c[0] + c[1] * eps + c[2] * eps ** 2)


ser1 = inv_dist_series(r1)
ser2 = inv_dist_series(r2)
sers = inv_dist_series(rs)
Pi1 = -K * m1 * ser1
Pi2 = -K * m2 * ser2
Pit = -K * rho * int_s(sers)
Pi_eps = sp.expand(Pi1 + Pi2 + Pit)
Pi_0 = Pi_eps.coeff(eps, 0)
Pi_1 = Pi_eps.coeff(eps, 1)
Pi_2 = Pi_eps.coeff(eps, 2)
cc = sp.cos(th) * sp.cos(be)
check_zero("zeroth order: Pi_0 = -K M / R_c", Pi_0 + K * M / Rc)
check_zero("first order: Pi_1 = (K/Rc^2) cos th cos be (m1 D1 - m2 D2 + rho int(s-D2)ds) = 0", Pi_1)
check_zero("first order term is exactly (K/Rc^2) cos th cos be * CM-sum", Pi_1 - K / Rc ** 2 * cc * cm_sum)
check_zero("second order: Pi_2 = -(K/(2 Rc^3)) J_e (3 cos^2 th cos^2 be - 1)",
           Pi_2 + K / (2 * Rc ** 3) * Je * (3 * cc ** 2 - 1))
Pi = (Pi_0 + Pi_2).subs(K, Om ** 2 * Rc ** 3)        # Omega^2 = K / Rc^3
Pi_target = -K * M / Rc - Om ** 2 / 2 * Je * (3 * cc ** 2 - 1)
check_zero("Pi = -K M/Rc - (Omega^2/2) J_e (3 cos^2 th cos^2 be - 1)", Pi - Pi_target.subs(K, Om ** 2 * Rc ** 3), strong=True)

# (18) with the 1/Rc factors restored
Pi1_18 = -K * m1 / Rc * (1 - D1 / Rc * cc + half * (D1 / Rc) ** 2 * (3 * cc ** 2 - 1))
Pi2_18 = -K * m2 / Rc * (1 + D2 / Rc * cc + half * (D2 / Rc) ** 2 * (3 * cc ** 2 - 1))
xv = D2 - s  # paper's x: distance from C toward body 2, x in [-Delta1, Delta2]
dPit_18 = -K * rho / Rc * (1 + xv / Rc * cc + half * (xv / Rc) ** 2 * (3 * cc ** 2 - 1))
check_zero("(18) Pi1 with 1/Rc factors = series", Pi1.subs(eps, 1) - Pi1_18)
check_zero("(18) Pi2 with 1/Rc factors = series", Pi2.subs(eps, 1) - Pi2_18)
check_zero("(18) dPi_t/dx with 1/Rc factors = series (x = Delta2 - s)", -K * rho * sers.subs(eps, 1) - dPit_18)
check_zero("(17) r_t^2 = Rc^2 + x^2 - 2 x Rc cos th cos be", dot(Rc * xhat + rs, Rc * xhat + rs)
           - (Rc ** 2 + xv ** 2 - 2 * xv * Rc * cc))

QL_grav = -sp.diff(Pi, L)
Qth_grav = -sp.diff(Pi, th)
Qbe_grav = -sp.diff(Pi, be)
check_zero("dJ_e/dL = 2 L v_e", sp.diff(Je, L) - 2 * L * ve)
check_zero("(19) Q_L = L v_e Omega^2 (3 cos^2 th cos^2 be - 1)", QL_grav - L * ve * Om ** 2 * (3 * cc ** 2 - 1))
check_zero("(19) Q_theta = -(3/2) J_e Omega^2 cos^2 be sin 2th",
           Qth_grav + sp.Rational(3, 2) * Je * Om ** 2 * sp.cos(be) ** 2 * sp.sin(2 * th))
check_zero("(19) Q_beta = -(3/2) J_e Omega^2 cos^2 th sin 2be",
           Qbe_grav + sp.Rational(3, 2) * Je * Om ** 2 * sp.cos(th) ** 2 * sp.sin(2 * be))

# ---------------------------------------------------------------------------
# 6. Lagrange equations (from the raw T computed from the velocities)
# ---------------------------------------------------------------------------
print("== 6. Lagrange equations (from the raw T computed from the velocities)  (t = %.1f s)" % (time.perf_counter() - START))
Qnp = [-Fn, 0, 0]
cth = sp.cos(th)
cbe, sbe = sp.cos(be), sp.sin(be)
s2th, s2be = sp.sin(2 * th), sp.sin(2 * be)
A_diag = [Me, Je, Je * cth ** 2]

# Route A: the raw T exactly as integrated from the velocities (expanded, not
# reduced), Lagrange operator applied with the total-derivative operator.
T_raw = sp.expand(T_rel)
lag_eqs = []
for qi, qdi, Qi in zip(Q_, QD, Qnp):
    lhs = ddt(sp.diff(T_raw, qdi)) - sp.diff(T_raw, qi)
    rhs = -sp.diff(Pi, qi) + Qi
    lag_eqs.append(sp.expand(lhs - rhs))
Amat, bvec = sp.linear_eq_to_matrix(lag_eqs, QDD)
check_zero("route A (raw T): mass matrix = diag(M_e, J_e, J_e cos^2 theta)", Amat - sp.diag(*A_diag))
sol_raw = [bvec[i] / A_diag[i] for i in range(3)]      # raw (unsimplified) accelerations

# Route B: T = M_e(L) L'^2/2 + J_e(L)(w_sy^2 + w_sz^2)/2 and
# Pi = -K M/R_c - Omega^2 J_e(L)(3 cos^2 th cos^2 be - 1)/2 with ABSTRACT
# functions M_e(L), J_e(L) (the reduced forms proved in sections 4-5), with
# L, theta, beta as sympy functions of t and sympy's own differentiation with
# respect to the Derivative objects.
MeF = sp.Function("M_e")(L)
JeF = sp.Function("J_e")(L)
T_gen = half * MeF * Ld ** 2 + half * JeF * wsq
Pi_gen = -K * M / Rc - Om ** 2 / 2 * JeF * (3 * cc ** 2 - 1)
qfun = (Lf, thf, bef)
dq_fun = {Ld: Lf.diff(t), thd: thf.diff(t), bed: bef.diff(t)}
T_B = to_fun(T_gen).subs(dq_fun)
Pi_B = to_fun(Pi_gen)
lag_B = []
for i, qf in enumerate(qfun):
    lhs = sp.diff(sp.diff(T_B, qf.diff(t)), t) - sp.diff(T_B, qf)
    lag_B.append(sp.expand(to_sym(lhs + sp.diff(Pi_B, qf)) - Qnp[i]))
A_B, b_B = sp.linear_eq_to_matrix(lag_B, QDD)
check_zero("route B (abstract M_e(L), J_e(L)): mass matrix = diag(M_e, J_e, J_e cos^2 theta)",
           A_B - sp.diag(MeF, JeF, JeF * cth ** 2))
gen_sol = [sp.simplify(b_B[i] / [MeF, JeF, JeF * cth ** 2][i]) for i in range(3)]

Re_brief = rho * Ld ** 2 * (m10 - m2 - 2 * rho * L) / (2 * M)
check_zero("R_e = (1/2) dM_e/dL L'^2 = rho L'^2 (m10 - m2 - 2 rho L)/(2M)", Re_der - Re_brief)
check_zero("R_e = rho L' dDelta/dt", Re_brief - rho * Ld * sp.diff(Dl, L) * Ld)

rhs20 = ve / Me * L * (thd ** 2 + 2 * thd * Om * cbe + bed ** 2 * cth ** 2 - Om ** 2 * cth ** 2 * sbe ** 2
                       + Om * bed * sbe * s2th + 3 * Om ** 2 * cth ** 2 * cbe ** 2) - (Fn + Re_brief) / Me
rhs21 = (-2 * ve / Je * L * Ld * (thd + Om * cbe) + half * Om ** 2 * s2th * sbe ** 2 - half * bed ** 2 * s2th
         + 2 * Om * bed * cth ** 2 * sbe - sp.Rational(3, 2) * Om ** 2 * s2th * cbe ** 2)
rhs22 = (-2 * ve / Je * L * Ld * (bed * cth ** 2 + half * Om * s2th * sbe) + thd * bed * s2th
         - 2 * Om * thd * cth ** 2 * sbe - 2 * Om ** 2 * cth ** 2 * s2be)
check_zero("(20) L'' route A (raw T) (with R_e = rho L'^2 (...)/(2M))", sol_raw[0] - rhs20)
check_zero("(21) theta'' route A (raw T)", sol_raw[1] - rhs21)
check_zero("(22) cos^2(theta) beta'' route A (raw T) (with 1/2 in the bracket and no L^2)", cth ** 2 * sol_raw[2] - rhs22)
Me_s, Je_s, ve_s, Re_s = sp.symbols("M_e J_e v_e R_e", positive=True)


def gen_to_explicit(expr):
    expr = expr.subs({sp.Derivative(JeF, L): sp.diff(Je, L), sp.Derivative(MeF, L): sp.diff(Me, L)})
    return expr.subs({JeF: Je, MeF: Me})


def gen_to_compact(expr):
    expr = expr.subs({sp.Derivative(JeF, L): 2 * L * ve_s, sp.Derivative(MeF, L): 2 * Re_s / Ld ** 2})
    return expr.subs({JeF: Je_s, MeF: Me_s})


comp_sub = {Me_s: Me, Je_s: Je, ve_s: ve, Re_s: Re_brief}
# the target forms (20)-(22) written with the compact symbols M_e, J_e, v_e, R_e
rhs_compact = [None, None, None]
rhs_compact[0] = (ve_s / Me_s * L * (thd ** 2 + 2 * thd * Om * cbe + bed ** 2 * cth ** 2 - Om ** 2 * cth ** 2 * sbe ** 2
                                     + Om * bed * sbe * s2th + 3 * Om ** 2 * cth ** 2 * cbe ** 2) - (Fn + Re_s) / Me_s)
rhs_compact[1] = (-2 * ve_s / Je_s * L * Ld * (thd + Om * cbe) + half * Om ** 2 * s2th * sbe ** 2 - half * bed ** 2 * s2th
                  + 2 * Om * bed * cth ** 2 * sbe - sp.Rational(3, 2) * Om ** 2 * s2th * cbe ** 2)
rhs_compact[2] = (-2 * ve_s / Je_s * L * Ld * (bed * cth ** 2 + half * Om * s2th * sbe) + thd * bed * s2th
                  - 2 * Om * thd * cth ** 2 * sbe - 2 * Om ** 2 * cth ** 2 * s2be)
for i, (a, b) in enumerate(zip(rhs_compact, (rhs20, rhs21, rhs22))):
    assert sp.expand(a.subs(comp_sub) - b) == 0  # same printed target, written in the compact symbols
compact = [sp.collect(sp.expand(sp.expand_trig(gen_to_compact(g))), [ve_s, Fn, Re_s], func=sp.factor) for g in gen_sol]
gen_display = [sp.collect(sp.expand(sp.expand_trig(g)), [sp.Derivative(JeF, L), sp.Derivative(MeF, L), Fn], func=sp.factor)
               for g in gen_sol]
check_zero("(20) L'' route B (J_e' = 2 L v_e, M_e' L'^2 = 2 R_e)", compact[0] - rhs_compact[0], strong=True)
check_zero("(21) theta'' route B", compact[1] - rhs_compact[1], strong=True)
check_zero("(22) cos^2(theta) beta'' route B", cth ** 2 * compact[2] - rhs_compact[2], strong=True)
for i, r in enumerate((rhs20, rhs21, rhs22 / cth ** 2)):
    check_zero(f"route B q{i+1}'' with the explicit M_e(L), J_e(L) substituted = (20)-(22)", gen_to_explicit(gen_sol[i]) - r)
# From here on the verified closed forms are used in place of the (equal) derived solutions.
sol = [rhs20, rhs21, rhs22 / cth ** 2]
sol_L, sol_th, sol_be = sol

# printed forms (OCR) for comparison
Re_printed = rho * L ** 2 * (m10 - m2 - 2 * L * rho) / (2 * M)
rhs20_printed = rhs20 + (Re_brief - Re_printed) / Me
rhs22_printed = (-2 * ve / Je * L * Ld * (bed * cth ** 2 + Om * s2th * sbe) + thd * bed * s2th
                 - 2 * Om * thd * cth ** 2 * sbe - 2 * L ** 2 * Om ** 2 * cth ** 2 * s2be)
diff20_printed = sp.factor(rhs20_printed - rhs20)
diff22_printed = rhs22_printed - rhs22
diff22_expected = -ve / Je * L * Ld * Om * s2th * sbe - 2 * (L ** 2 - 1) * Om ** 2 * cth ** 2 * s2be
check_nonzero("printed (20) with R_e = rho L^2(...)/(2M) minus derived", diff20_printed)
check_nonzero("printed (22) minus derived", diff22_printed)
check_zero("printed (22) - derived = -(v_e/J_e) L L' Omega sin2th sin be - 2(L^2-1) Omega^2 cos^2 th sin 2be",
           diff22_printed - diff22_expected)

# symmetry beta -> -beta
check_zero("symmetry: L'' even under (beta, beta') -> -(beta, beta')", sol_L.subs(flipb, simultaneous=True) - sol_L)
check_zero("symmetry: theta'' even under (beta, beta') -> -(beta, beta')", sol_th.subs(flipb, simultaneous=True) - sol_th)
check_zero("symmetry: beta'' odd under (beta, beta') -> -(beta, beta')", sol_be.subs(flipb, simultaneous=True) + sol_be)

# ---------------------------------------------------------------------------
# 7. Jacobi integral
# ---------------------------------------------------------------------------
print("== 7. Jacobi integral  (t = %.1f s)" % (time.perf_counter() - START))
h = sum(qdi * sp.diff(T_target, qdi) for qdi in QD) - T_target + Pi
check_zero("h = sum q'_i dT/dq'_i - T + Pi = T2 - T0 + Pi", h - (T2_hand - T0_hand + Pi))
# the same for arbitrary functions M_e(L), J_e(L) (with the generic accelerations)
h_gen = sum(qdi * sp.diff(T_gen, qdi) for qdi in QD) - T_gen + Pi_gen
dh_gen = ddt(h_gen).subs({Ldd: gen_sol[0], thdd: gen_sol[1], bedd: gen_sol[2]})
# at a point the identity is algebraic in the values M_e, M_e', J_e, J_e' -> replace them by symbols
_Mv, _Mp, _Jv, _Jp = sp.symbols("M_v M_p J_v J_p", positive=True)
dh_gen = dh_gen.subs({sp.Derivative(JeF, L): _Jp, sp.Derivative(MeF, L): _Mp}).subs({JeF: _Jv, MeF: _Mv})
check_zero("dh/dt = -F_n L' for arbitrary M_e(L), J_e(L) (generic accelerations)", dh_gen + Fn * Ld, strong=True)
# printed (22) and printed R_e violate the energy balance
dh_pr22 = ddt(h).subs({Ldd: sol_L, thdd: sol_th, bedd: rhs22_printed / cth ** 2}) + Fn * Ld
dh_prRe = ddt(h).subs({Ldd: rhs20_printed, thdd: sol_th, bedd: sol_be}) + Fn * Ld
check_nonzero("energy balance with printed (22): dh/dt + F_n L'", dh_pr22)
check_nonzero("energy balance with printed R_e: dh/dt + F_n L'", dh_prRe)
# residual identity, in the generic symbols (J_e' = 2 L v_e -> v_e = J_p/(2L))
pr22_gen = (-_Jp / _Jv * Ld * (bed * cth ** 2 + Om * s2th * sbe) + thd * bed * s2th
            - 2 * Om * thd * cth ** 2 * sbe - 2 * L ** 2 * Om ** 2 * cth ** 2 * s2be)
gsym = lambda ex: ex.subs({sp.Derivative(JeF, L): _Jp, sp.Derivative(MeF, L): _Mp}).subs({JeF: _Jv, MeF: _Mv})
dh_gen_pr22 = gsym(ddt(h_gen).subs({Ldd: gen_sol[0], thdd: gen_sol[1], bedd: pr22_gen / cth ** 2})) + Fn * Ld
check_zero("  ... residual with printed (22) = J_e cos^2 th beta' (beta''_pr - beta'')",
           dh_gen_pr22 - _Jv * bed * (pr22_gen - cth ** 2 * gsym(gen_sol[2])))

# ---------------------------------------------------------------------------
# 8. Extra consistency checks
# ---------------------------------------------------------------------------
print("== 8. Extra consistency checks  (t = %.1f s)" % (time.perf_counter() - START))
check_zero("limit m10 -> oo: M_e -> m2 + rho L", sp.limit(Me, m10, sp.oo) - (m2 + rho * L))
check_zero("limit m10 -> oo: v_e -> m2 + rho L/2", sp.limit(ve, m10, sp.oo) - (m2 + rho * L / 2))
check_zero("limit m10 -> oo: J_e -> L^2 (m2 + rho L/3)", sp.limit(Je, m10, sp.oo) - L ** 2 * (m2 + rho * L / 3))
eqpt = {th: 0, be: 0, thd: 0, bed: 0, Ld: 0, Fn: 3 * ve * Om ** 2 * L}
check_zero("equilibrium theta=beta=0, rates 0, F_n = 3 v_e Omega^2 L (law (24) at L=L_end): all accelerations 0",
           sp.Matrix([sol_L.subs(eqpt), sol_th.subs(eqpt), sol_be.subs(eqpt)]))
check_zero("rho -> 0: J_e -> m10 m2 L^2/M, M_e = v_e -> m10 m2/M",
           sp.Matrix([Je.subs(rho, 0) - m10 * m2 * L ** 2 / M, Me.subs(rho, 0) - m10 * m2 / M, ve.subs(rho, 0) - m10 * m2 / M]))

N_FAIL = sum(1 for c in CHECKS if not c[1])

# ---------------------------------------------------------------------------
# Markdown report
# ---------------------------------------------------------------------------
md("# Derivation of the nominal 3-DOF tether-deployment equations")
md()
md("Generated by `validation/derive_equations.py` (sympy %s). Do not edit by hand; re-run the script." % sp.__version__)
md()
md("Reference: Yu. M. Zabolotnov, *Control of the Deployment of an Orbital Tether System*, section "
   "\"Model for constructing nominal programs\", eqs (1)-(22). Paper equation numbers below refer to that text "
   "(OCR copy `/work/shared/paper/000_dcfdf280a28e4276.txt`).")
md()
md("Every identity stated below is checked by the script twice. (i) Symbolically: the difference of the two sides is "
   "shown to be exactly zero by `expand`, or by an exact reduction (after `expand_trig`, $\\sin a\\to s_a$, "
   "$\\cos a\\to c_a$, the normal form modulo $s_a^2+c_a^2-1$ is computed and every coefficient is `cancel`led; "
   "a Groebner-basis `reduced` is the fallback), or by `sympy.simplify`/`trigsimp`. For the main results "
   "($T$, $\\Pi$, (20)-(22) in the abstract-$M_e,J_e$ route, $\\dot h$) `sympy.simplify` of the difference is "
   "*additionally* required to return 0 (marked \"+ simplify\"). (ii) Numerically: the difference is evaluated at four "
   "random rational points with 80-digit floats (60 significant digits reported) and must be below $10^{-40}$; "
   "claimed differences from the printed paper are shown to be non-zero the same way. The full list of checks is in "
   "section 11.")
md()
md("**Result: %d checks, %d failed.** The derivation reproduces (19) and (21) exactly as printed, (20) after "
   "correcting $R_e$ ($\\dot L^2$, not $L^2$), and (22) after two corrections (first bracket contains "
   "$\\tfrac12\\Omega\\sin2\\theta\\sin\\beta$, not $\\Omega\\sin2\\theta\\sin\\beta$; last term has no factor "
   "$L^2$); see section 9. The corrected forms are exactly the target forms (20)-(22) of section 10. The model is "
   "symmetric under $\\beta\\to-\\beta$, so the opposite sign convention for $e_z$ gives identical equations." % (len(CHECKS), N_FAIL))
md()

md("## 1. Conventions and geometry")
md()
md("Generalized coordinates $q=(L,\\theta,\\beta)$, SI units. Total mass and mass of body 1:")
eq("M = m_1^0 + m_2 = \\text{const},\\qquad m_1 = m_1^0-\\rho L,\\qquad m_1+m_2+\\rho L = M .")
md("Orbital frame $Cxyz$ at the centre of mass $C$: $x$ radial outward, $y$ along-track, $z$ orbit normal; it rotates "
   "with $\\boldsymbol\\Omega=\\Omega\\,\\mathbf z$, $\\Omega^2=K/R_c^3$. The tether direction (from $C$ toward body 1) is")
eq("\\mathbf e = " + lx(e.T) + "^{T},\\qquad |\\mathbf e| = 1,")
md("i.e. $\\mathbf e = R_y(-\\beta)R_z(\\theta)\\,\\mathbf x$ (first a rotation about the orbital $y$ axis, then about the "
   "new $z$ axis). Distances of the bodies from $C$:")
eq("\\Delta_1 = " + lx(D1) + ",\\qquad \\Delta_2 = " + lx(D2) + ",")
eq("\\Delta_1+\\Delta_2 = L,\\qquad \\Delta_1' \\equiv \\frac{d\\Delta_1}{dL} = \\frac{m_2+\\rho L}{M},\\qquad "
   "\\Delta_2' = \\frac{m_1^0-\\rho L}{M}\\quad\\text{(13)}.")
md("Positions relative to $C$: body 1 at $\\mathbf r_1=\\Delta_1\\mathbf e$, body 2 at $\\mathbf r_2=-\\Delta_2\\mathbf e$. "
   "The inextensible tether is attached to body 2 and pays out of body 1, so the material point at arc distance "
   "$s\\in[0,L]$ from body 2 is at $\\mathbf r(s)=\\mathbf r_2+s\\,\\mathbf e=(s-\\Delta_2)\\mathbf e$, with $s$ fixed for a "
   "given material point. The centre-of-mass condition holds:")
eq("m_1\\Delta_1 - m_2\\Delta_2 + \\rho\\int_0^L (s-\\Delta_2)\\,ds = 0 .")
md("The tether midpoint lies at $-\\Delta\\,\\mathbf e$ with (12)")
eq("\\Delta = \\frac L2-\\Delta_1 = " + lx(sp.factor(Dl)) + ".")
md("Printed eq (3) reads $\\mathbf r_1=\\mathbf R_c-\\frac{m_1-L\\rho/2}{M}\\Delta\\mathbf r$, "
   "$\\mathbf r_2=\\mathbf R_c+\\frac{m_2^0-L\\rho/2}{M}\\Delta\\mathbf r$ with $\\Delta\\mathbf r=\\mathbf r_2-\\mathbf r_1$; "
   "consistency ($\\mathbf r_2-\\mathbf r_1=\\Delta\\mathbf r$) needs the two coefficients to add up to 1, which the printed ones "
   "do not ($" + lx(sp.simplify(c3_printed)) + "$). The correct coefficients are $\\Delta_1/L=(m_2+L\\rho/2)/M$ and "
   "$\\Delta_2/L=(m_1^0-L\\rho/2)/M$ (as used in (5)-(6)).")
md()

md("## 2. Velocities (differentiation of the positions)")
md()
md("$L,\\theta,\\beta$ are sympy functions of $t$. The inertial velocity of a relative position $\\mathbf r$ with "
   "orbital-frame components is $\\dot{\\mathbf r}|_{\\rm rot}+\\Omega\\mathbf z\\times\\mathbf r$. For the unit vector:")
eq("\\dot{\\mathbf e} = " + lx(sp.simplify(edot).T) + "^{T},\\qquad \\mathbf e\\cdot\\dot{\\mathbf e}=0 .")
md("Differentiating the positions (the material coordinate $s$ is constant) gives")
eq("\\mathbf v_1 = \\Delta_1'\\dot L\\,\\mathbf e + \\Delta_1\\dot{\\mathbf e},\\qquad "
   "\\mathbf v_2 = -\\Delta_2'\\dot L\\,\\mathbf e - \\Delta_2\\dot{\\mathbf e},\\qquad "
   "\\mathbf v(s) = \\mathbf v_2 + s\\,\\dot{\\mathbf e} = -\\Delta_2'\\dot L\\,\\mathbf e + (s-\\Delta_2)\\dot{\\mathbf e}.")
md("Note that the tether material moves along $\\mathbf e$ with body 2 ($-\\Delta_2'\\dot L$); at the exit point $s=L$ "
   "it moves with $-\\dot L\\,\\mathbf e$ relative to body 1.")
md()
md("Cross-check with fully inertial coordinates $\\mathbf X=R_z(u)(R_c\\mathbf x+\\mathbf r)$, $u=\\Omega t$. For body 1:")
eq("x_1 = (R_c+\\Delta_1\\cos\\theta\\cos\\beta)\\cos u-\\Delta_1\\sin\\theta\\sin u,\\quad "
   "y_1 = (R_c+\\Delta_1\\cos\\theta\\cos\\beta)\\sin u+\\Delta_1\\sin\\theta\\cos u,\\quad "
   "z_1 = \\Delta_1\\cos\\theta\\sin\\beta,")
md("and the same with $\\Delta_1\\to-\\Delta_2$ for body 2. The printed (5)-(6) lack the factor $\\sin\\theta$ in the "
   "along-track terms; with the printed form $|\\mathbf X_1-\\mathbf R_c|^2-\\Delta_1^2=" + lx(sp.factor(printed5_defect))
   + "\\neq 0$, whereas the corrected form gives exactly $\\Delta_1^2$ and reproduces $r_1^2$, $r_2^2$ of (16). "
   "$R_z^T\\dot{\\mathbf X}_1=\\Omega R_c\\mathbf y+\\mathbf v_1$ was verified.")
md()

md("## 3. Angular velocity of the tether frame, eq (11)")
md()
md("Tether frame $\\mathbf x_t=\\mathbf e$, $\\mathbf y_t=" + lx(yt.T) + "^T$, $\\mathbf z_t=" + lx(zt.T)
   + "^T$ (orthonormal, right-handed, $[\\mathbf x_t\\,\\mathbf y_t\\,\\mathbf z_t]=R_y(-\\beta)R_z(\\theta)$). "
   "From $R^T\\dot R$ with $R=R_z(\\Omega t)R_y(-\\beta)R_z(\\theta)$ (tether-frame components):")
eq("\\omega_x = " + lx(w_x) + ",\\qquad \\omega_y = " + lx(w_y) + ",\\qquad \\omega_z = " + lx(w_z) + ".")
md("Compared with the paper's (11), $\\omega_{sx}=\\dot\\beta\\sin\\theta-\\Omega\\cos\\theta\\sin\\beta$, "
   "$\\omega_{sy}=\\dot\\beta\\cos\\theta+\\Omega\\sin\\theta\\sin\\beta$, $\\omega_{sz}=\\dot\\theta+\\Omega\\cos\\beta$:")
eq("\\omega_x=-\\omega_{sx},\\qquad \\omega_y=-\\omega_{sy},\\qquad \\omega_z=\\omega_{sz}.")
md("**Sign convention:** with $e_z=+\\cos\\theta\\sin\\beta$ (the convention of this project and of (5)-(6)) both "
   "$\\omega_x$ and $\\omega_y$ have the opposite sign to (11). (11) is reproduced exactly with $e_z=-\\cos\\theta\\sin\\beta$ "
   "(a right-handed rotation $R_y(+\\beta)$, i.e. $\\beta\\to-\\beta$). Only $\\omega_y^2+\\omega_z^2$ enters $T$, so the "
   "equations are unaffected (the model is symmetric under $\\beta\\to-\\beta$, section 6). Also verified: "
   "$\\dot{\\mathbf e}=\\boldsymbol\\omega\\times\\mathbf e=\\omega_z\\mathbf y_t-\\omega_y\\mathbf z_t$ and")
eq("|\\dot{\\mathbf e}|^2 = \\omega_{sy}^2+\\omega_{sz}^2 = (\\dot\\beta\\cos\\theta+\\Omega\\sin\\theta\\sin\\beta)^2+(\\dot\\theta+\\Omega\\cos\\beta)^2 .")
md()

md("## 4. Kinetic energy")
md()
md("Inertial velocity of every point $=\\mathbf V_c+\\mathbf v$ with $\\mathbf V_c=\\Omega R_c\\mathbf y$. Then (identity, verified)")
eq("T_{\\rm inertial} = \\tfrac12 M V_c^2 + \\mathbf V_c\\cdot\\mathbf P + T,\\qquad "
   "\\mathbf P = m_1\\mathbf v_1+m_2\\mathbf v_2+\\rho\\int_0^L\\mathbf v(s)\\,ds,")
md("and the relative momentum vanishes identically:")
eq("\\mathbf P = \\big[m_1\\Delta_1' - (m_2+\\rho L)\\Delta_2'\\big]\\dot L\\,\\mathbf e + "
   "\\Big[m_1\\Delta_1-m_2\\Delta_2+\\rho\\!\\int_0^L(s-\\Delta_2)ds\\Big]\\dot{\\mathbf e} = 0,")
md("the first bracket because $m_1(m_2+\\rho L)/M-(m_2+\\rho L)m_1/M=0$, the second by the centre-of-mass condition. "
   "$\\tfrac12MV_c^2$ is constant, so only the relative kinetic energy")
eq("T = \\tfrac12 m_1|\\mathbf v_1|^2+\\tfrac12 m_2|\\mathbf v_2|^2+\\int_0^L\\tfrac12\\rho\\,|\\mathbf v_2+s\\dot{\\mathbf e}|^2ds")
md("enters. Using $\\mathbf e\\cdot\\dot{\\mathbf e}=0$:")
eq("T = \\tfrac12\\big[m_1\\Delta_1'^2+(m_2+\\rho L)\\Delta_2'^2\\big]\\dot L^2 + "
   "\\tfrac12\\Big[m_1\\Delta_1^2+m_2\\Delta_2^2+\\rho\\!\\int_0^L(s-\\Delta_2)^2ds\\Big]|\\dot{\\mathbf e}|^2 "
   "= \\tfrac12 M_e\\dot L^2+\\tfrac12 J_e(\\omega_{sy}^2+\\omega_{sz}^2),")
eq("M_e = " + lx(Me) + ",\\qquad J_e = " + lx(Je) + ".")
md("The full $T$ obtained by sympy from the velocities was checked to equal this expression. $J_e$ also equals "
   "$m_1\\Delta_1^2+m_2\\Delta_2^2+\\rho L\\Delta^2+\\rho L^3/12$ (the paper's König split (7), (15)). "
   "The paper's (7)+(15) with $V_r=\\dot\\Delta_2$ gives exactly the material tether energy; the alternative "
   "\"$V_r=\\dot\\Delta_1$\" mentioned in the paper would change the tether energy by $"
   + lx(Tt_alt_diff) + "$, so the statement that the result is the same for either position of the tether's centre of mass "
   "holds only for $V_r=\\dot\\Delta_2$ (the printed $M_e$ corresponds to this choice).")
md()
md("Split by powers of the rates:")
eq("T_2 = \\tfrac12 M_e\\dot L^2+\\tfrac12 J_e\\big(\\dot\\theta^2+\\dot\\beta^2\\cos^2\\theta\\big),\\quad "
   "T_1 = J_e\\Omega\\big(\\dot\\theta\\cos\\beta+\\dot\\beta\\sin\\theta\\cos\\theta\\sin\\beta\\big),\\quad "
   "T_0 = \\tfrac12 J_e\\Omega^2\\big(\\cos^2\\beta+\\sin^2\\theta\\sin^2\\beta\\big).")
md()

md("## 5. Potential energy and generalized gravity forces")
md()
md("For a point of mass $m$ at relative position $\\mathbf r$, with $\\epsilon$ book-keeping $|\\mathbf r|/R_c$:")
eq("-\\frac{K m}{|R_c\\mathbf x+\\mathbf r|} = -\\frac{Km}{R_c}\\Big[1-\\frac{\\mathbf x\\cdot\\mathbf r}{R_c}"
   "+\\frac{3(\\mathbf x\\cdot\\mathbf r)^2-|\\mathbf r|^2}{2R_c^2}\\Big]+O(\\epsilon^3),")
md("with $\\mathbf x\\cdot\\mathbf e=\\cos\\theta\\cos\\beta$. Applied to body 1 ($\\mathbf r_1=\\Delta_1\\mathbf e$), body 2 "
   "($-\\Delta_2\\mathbf e$) and the tether material ($(s-\\Delta_2)\\mathbf e$, integrated over $s\\in[0,L]$) this is "
   "(18) **with the factors $1/R_c$ restored**:")
eq("\\Pi_1 \\approx -\\frac{Km_1}{R_c}\\Big[1-\\frac{\\Delta_1}{R_c}\\cos\\theta\\cos\\beta+\\frac{\\Delta_1^2}{2R_c^2}(3\\cos^2\\theta\\cos^2\\beta-1)\\Big],\\quad"
   "\\Pi_2 \\approx -\\frac{Km_2}{R_c}\\Big[1+\\frac{\\Delta_2}{R_c}\\cos\\theta\\cos\\beta+\\frac{\\Delta_2^2}{2R_c^2}(\\dots)\\Big],")
eq("d\\Pi_t \\approx -\\frac{K\\rho\\,dx}{R_c}\\Big[1+\\frac{x}{R_c}\\cos\\theta\\cos\\beta+\\frac{x^2}{2R_c^2}(3\\cos^2\\theta\\cos^2\\beta-1)\\Big],\\quad x=\\Delta_2-s\\in[-\\Delta_1,\\Delta_2].")
md("Summing, order by order:")
eq("\\Pi^{(0)} = -\\frac{KM}{R_c},\\qquad \\Pi^{(1)} = \\frac{K}{R_c^2}\\cos\\theta\\cos\\beta\\Big[m_1\\Delta_1-m_2\\Delta_2+\\rho\\!\\int_0^L(s-\\Delta_2)ds\\Big] = 0,")
eq("\\Pi^{(2)} = -\\frac{K}{2R_c^3}J_e\\,(3\\cos^2\\theta\\cos^2\\beta-1),\\qquad\\text{so}\\qquad "
   "\\Pi = -\\frac{KM}{R_c}-\\frac{\\Omega^2}{2}J_e\\,(3\\cos^2\\theta\\cos^2\\beta-1).")
md("The first-order terms cancel because of the centre-of-mass condition. With $\\dfrac{dJ_e}{dL}=2Lv_e$, "
   "$v_e=" + lx(ve) + "$ (verified):")
eq("Q_L^{g}=-\\frac{\\partial\\Pi}{\\partial L} = Lv_e\\Omega^2(3\\cos^2\\theta\\cos^2\\beta-1),\\quad "
   "Q_\\theta^{g} = -\\tfrac32J_e\\Omega^2\\cos^2\\beta\\sin2\\theta,\\quad "
   "Q_\\beta^{g} = -\\tfrac32J_e\\Omega^2\\cos^2\\theta\\sin2\\beta,")
md("which is (19) exactly. Non-potential forces: the nominal tension does work only on $\\delta L$, "
   "$Q_L=-F_n$, $Q_\\theta=Q_\\beta=0$.")
md()

md("## 6. Lagrange equations")
md()
md("$\\dfrac{d}{dt}\\dfrac{\\partial T}{\\partial\\dot q_i}-\\dfrac{\\partial T}{\\partial q_i} = -\\dfrac{\\partial\\Pi}{\\partial q_i}+Q_i$ "
   "was formed in two independent ways.\n\n"
   "- **Route A** uses the raw $T$ exactly as integrated from the velocities of section 2 (expanded, *not* the reduced "
   "form) together with the $\\Pi$ obtained from the series of section 5, and the total-derivative operator "
   "$d/dt=\\sum(\\dot q_i\\partial_{q_i}+\\ddot q_i\\partial_{\\dot q_i})$ on symbols.\n"
   "- **Route B** uses $T=\\tfrac12M_e(L)\\dot L^2+\\tfrac12J_e(L)(\\omega_{sy}^2+\\omega_{sz}^2)$ and "
   "$\\Pi=-KM/R_c-\\tfrac12\\Omega^2J_e(L)(3\\cos^2\\theta\\cos^2\\beta-1)$ with *abstract* functions $M_e(L)$, "
   "$J_e(L)$, with $L,\\theta,\\beta$ as sympy functions of $t$ and sympy's differentiation with respect to the "
   "`Derivative` objects.\n\n"
   "In both routes the equations are linear in the accelerations with mass matrix")
eq("A = " + lx(sp.diag(Me_s, Je_s, Je_s * sp.cos(th) ** 2)) + ",")
md("(verified). Route B, solved (sympy output, $J_e'=dJ_e/dL$, $M_e'=dM_e/dL$):")
for name, g in zip(("\\ddot L", "\\ddot\\theta", "\\ddot\\beta"), gen_display):
    eq(name + " = " + lx(g))
md("Note the structure: the $J_e'$ terms are $-(J_e'/J_e)\\dot L\\,\\omega_{sz}$ in $\\ddot\\theta$ and "
   "$-(J_e'/J_e)\\dot L\\,\\omega_{sy}/\\cos\\theta$ in $\\ddot\\beta$ (the rate of change of the angular "
   "momentum $J_e\\omega$ through the growing inertia), which fixes the factor $\\tfrac12$ in the bracket of (22). "
   "Substituting $J_e'=2Lv_e$ and $M_e'\\dot L^2=2R_e$ with")
eq("R_e = \\tfrac12\\frac{dM_e}{dL}\\dot L^2 = " + lx(sp.factor(Re_brief)) + " = \\rho\\dot L\\,\\dot\\Delta .")
md("gives the compact forms of section 10. Comparison with the target forms (20)-(22) (route A: fully explicit masses; "
   "route B: compact symbols, plus a separate check with the explicit $M_e(L)$, $J_e(L)$ substituted):")
for lab, nm in (("(20)", "(20) L''"), ("(21)", "(21) theta''"), ("(22)", "(22) cos^2(theta) beta''")):
    md("- %s, route A (raw $T$): %s; route B: %s" % (lab, status(nm + " route A"), status(nm + " route B")))
md()
md("**Symmetry $\\beta\\to-\\beta$** (with $\\dot\\beta\\to-\\dot\\beta$): $\\ddot L$ and $\\ddot\\theta$ are even, "
   "$\\ddot\\beta$ is odd - verified, so the opposite sign convention for $e_z$ (paper's (11)) yields the same equations "
   "with $\\beta$ replaced by $-\\beta$; the odd-in-$\\beta$ terms $\\Omega\\dot\\beta\\sin\\beta\\sin2\\theta$ (20), "
   "$2\\Omega\\dot\\beta\\cos^2\\theta\\sin\\beta$ (21) are even overall, and every term of (22) is odd, so no term "
   "changes sign.")
md()

md("## 7. Jacobi-type integral")
md()
md("Since $T$ and $\\Pi$ do not depend on $t$ explicitly,")
eq("h = \\sum_i \\dot q_i\\frac{\\partial T}{\\partial\\dot q_i}-T+\\Pi = T_2-T_0+\\Pi "
   "= \\tfrac12M_e\\dot L^2+\\tfrac12J_e(\\dot\\theta^2+\\dot\\beta^2\\cos^2\\theta)"
   "-\\tfrac12J_e\\Omega^2(\\cos^2\\beta+\\sin^2\\theta\\sin^2\\beta)-\\frac{KM}{R_c}-\\frac{\\Omega^2}{2}J_e(3\\cos^2\\theta\\cos^2\\beta-1),")
eq("\\frac{dh}{dt} = \\sum_i Q_i\\dot q_i = -F_n\\dot L .")
md("This was verified by substituting the route-B accelerations into $dh/dt$ for *arbitrary* $M_e(L)$, $J_e(L)$ "
   "(so in particular for the explicit ones): " + status("dh/dt = -F_n L'") + ". $h$ itself was checked to equal "
   "$T_2-T_0+\\Pi$ with the explicit $T_2$, $T_0$ of section 4.")
md("With the printed (22) instead, $\\dot h+F_n\\dot L = J_e\\cos^2\\theta\\,\\dot\\beta\\,(\\ddot\\beta_{\\rm printed}-\\ddot\\beta)\\neq0$; "
   "with the printed $R_e$ the residual is $\\dot L\\,(R_e^{\\rm derived}-R_e^{\\rm printed})\\neq 0$. Both printed forms therefore "
   "violate the energy balance.")
md()

md("## 8. Further consistency checks")
md()
md("- $m_1^0\\to\\infty$: $M_e\\to m_2+\\rho L$, $v_e\\to m_2+\\rho L/2$, $J_e\\to L^2(m_2+\\rho L/3)$ (the paper's limiting case).")
md("- $\\rho\\to0$: $M_e=v_e\\to m_1^0m_2/M$, $J_e\\to m_1^0m_2L^2/M$.")
md("- Equilibrium $\\theta=\\beta=0$, all rates zero, $F_n=3v_e\\Omega^2L$ (law (24) at $L=L_{\\rm end}$, $V=0$): all three "
   "accelerations vanish.")
md()

md("## 9. Differences between the printed paper (OCR) and the derivation")
md()
md("| # | Eq. | Printed (OCR) | Derived / corrected | Evidence |")
md("|---|-----|---------------|---------------------|----------|")
rows = [
    ("1", "(22)", "$-2\\frac{v_e}{J_e}L\\dot L(\\dot\\beta\\cos^2\\theta+\\Omega\\sin2\\theta\\sin\\beta)$",
     "$-2\\frac{v_e}{J_e}L\\dot L(\\dot\\beta\\cos^2\\theta+\\tfrac12\\Omega\\sin2\\theta\\sin\\beta)$",
     "Lagrange derivation; bracket must be $\\cos\\theta\\,\\omega_{sy}=\\partial T/\\partial\\dot\\beta\\,/J_e$; energy balance fails with the printed form"),
    ("2", "(22)", "$-2L^2\\Omega^2\\cos^2\\theta\\sin2\\beta$", "$-2\\Omega^2\\cos^2\\theta\\sin2\\beta$",
     "dimension (printed term has m$^2$/s$^2$, the others 1/s$^2$); derivation ($-\\tfrac12$ from $T$, $-\\tfrac32$ from $Q_\\beta$); energy balance"),
    ("3", "$R_e$ in (20)", "$R_e=\\rho L\\dot\\Delta=\\rho L^2\\frac{m_1^0-m_2-2L\\rho}{2M}$",
     "$R_e=\\rho\\dot L\\dot\\Delta=\\rho\\dot L^2\\frac{m_1^0-m_2-2L\\rho}{2M}=\\tfrac12M_e'\\dot L^2$",
     "dimension ($R_e$ must be a force; $\\rho L^2$ is kg·m, $\\rho L\\dot\\Delta$ is kg·m/s); derivation; energy balance"),
    ("4", "(18)", "$1\\mp\\Delta_{1,2}\\cos\\theta\\cos\\beta+\\tfrac12\\Delta_{1,2}^2(\\dots)$, $1+x\\cos\\theta\\cos\\beta+\\dots$",
     "$1\\mp\\frac{\\Delta_{1,2}}{R_c}\\cos\\theta\\cos\\beta+\\frac{\\Delta_{1,2}^2}{2R_c^2}(\\dots)$; $d\\Pi_t$ also needs $dx$",
     "dimension (1 + length); Taylor series of (16)-(17) (verified)"),
    ("5", "(5)-(6)", "along-track terms $\\mp L\\frac{m_2+L\\rho/2}{M}\\sin u$, $\\pm\\dots\\cos u$",
     "$\\mp\\Delta_1\\sin\\theta\\sin u$, $\\pm\\Delta_1\\sin\\theta\\cos u$ (same for body 2)",
     "printed form gives $|\\mathbf r_1-\\mathbf R_c|^2=\\Delta_1^2(1+\\cos^2\\theta)$ and contradicts (16); $\\theta=\\beta=0$ must give a radial tether"),
    ("6", "(3)", "$\\mathbf r_1=\\mathbf R_c-\\frac{m_1-L\\rho/2}{M}\\Delta\\mathbf r$, $\\mathbf r_2=\\mathbf R_c+\\frac{m_2^0-L\\rho/2}{M}\\Delta\\mathbf r$",
     "$\\mathbf r_1=\\mathbf R_c-\\frac{m_2+L\\rho/2}{M}\\Delta\\mathbf r$, $\\mathbf r_2=\\mathbf R_c+\\frac{m_1^0-L\\rho/2}{M}\\Delta\\mathbf r$",
     "coefficients must sum to 1 for $\\mathbf r_2-\\mathbf r_1=\\Delta\\mathbf r$; printed sum is $1-2\\rho L/M$ (with $m_1=m_1^0-\\rho L$); corrected form agrees with (5)"),
    ("7", "(11)", "$\\omega_{sx},\\omega_{sy}$ as printed", "$\\omega_x=-\\omega_{sx}$, $\\omega_y=-\\omega_{sy}$, $\\omega_z=\\omega_{sz}$ for $e_z=+\\cos\\theta\\sin\\beta$",
     "sign convention only: (11) holds exactly for $e_z=-\\cos\\theta\\sin\\beta$; $T$ depends on $\\omega_{sy}^2+\\omega_{sz}^2$ only; equations symmetric under $\\beta\\to-\\beta$"),
    ("8", "(10)", "$\\mathbf V_s = D\\,(\\omega_{sx},\\omega_{sy},\\omega_{sz})^T\\Delta$",
     "$\\mathbf V_s = D\\,(\\boldsymbol\\omega\\times(-\\Delta\\mathbf x_t)) = D\\,(0,-\\omega_{sz}\\Delta,\\omega_{sy}\\Delta)^T$",
     "a velocity of a point on the $x_t$ axis has no $x_t$ component; $|\\mathbf V_s|^2$ must be $\\Delta^2(\\omega_{sy}^2+\\omega_{sz}^2)$ to be consistent with (15) and $J_e$ (probably notation, not an error in the final equations)"),
    ("9", "(14) text", "\"otherwise $V_r=\\dot\\Delta_1$\"; \"the final expressions are the same for any position\"",
     "$V_r=\\dot\\Delta_2$ always (material attached to body 2)",
     "with $V_r=\\dot\\Delta_1$ the tether energy changes by $\\tfrac12\\rho L(\\dot\\Delta_1^2-\\dot\\Delta_2^2)\\neq0$ and $\\mathbf P\\neq0$; printed $M_e$ corresponds to $V_r=\\dot\\Delta_2$"),
    ("10", "text after (3)", "\"$M$ is the center of mass of the system\"", "$M$ is the total mass $m_1^0+m_2$", "(2): $M\\mathbf R_c=\\sum m\\mathbf r$"),
    ("11", "text after (22)", "\"$m_1^0\\ge m_2,\\rho L$\"", "$m_1^0\\gg m_2,\\rho L$", "limits $M_e\\to m_2+\\rho L$ etc. require $m_1^0\\to\\infty$ (verified)"),
]
for r in rows:
    md("| " + " | ".join(r) + " |")
md()
md("Difference printed (22) $-$ derived (right-hand side of $\\cos^2\\theta\\,\\ddot\\beta$), verified:")
eq("\\Big[\\cos^2\\theta\\,\\ddot\\beta\\Big]_{\\rm printed}-\\Big[\\cos^2\\theta\\,\\ddot\\beta\\Big]_{\\rm derived} = "
   "-\\frac{v_e}{J_e}L\\dot L\\,\\Omega\\sin2\\theta\\sin\\beta-2(L^2-1)\\,\\Omega^2\\cos^2\\theta\\sin2\\beta .")
md("Equations (19), (21), $J_e$, $v_e$, $M_e$, (12), (13), (16), (17) agree with the derivation as printed.")
md()

md("## 10. Final equations")
md()
md("### sympy output (compact symbols $M_e,J_e,v_e,R_e$ substituted back; each verified equal to the explicit derivation)")
for name, c in zip(("\\ddot L", "\\ddot\\theta", "\\ddot\\beta"), compact):
    eq(name + " = " + lx(c))
md("### Tidy form")
eq("\\ddot L = \\frac{v_e}{M_e}L\\Big(\\dot\\theta^2+2\\dot\\theta\\Omega\\cos\\beta+\\dot\\beta^2\\cos^2\\theta"
   "-\\Omega^2\\cos^2\\theta\\sin^2\\beta+\\Omega\\dot\\beta\\sin\\beta\\sin2\\theta+3\\Omega^2\\cos^2\\theta\\cos^2\\beta\\Big)"
   "-\\frac{F_n+R_e}{M_e}\\qquad(20)")
eq("\\ddot\\theta = -2\\frac{v_e}{J_e}L\\dot L(\\dot\\theta+\\Omega\\cos\\beta)+\\tfrac12\\Omega^2\\sin2\\theta\\sin^2\\beta"
   "-\\tfrac12\\dot\\beta^2\\sin2\\theta+2\\Omega\\dot\\beta\\cos^2\\theta\\sin\\beta-\\tfrac32\\Omega^2\\sin2\\theta\\cos^2\\beta\\qquad(21)")
eq("\\cos^2\\theta\\,\\ddot\\beta = -2\\frac{v_e}{J_e}L\\dot L\\big(\\dot\\beta\\cos^2\\theta+\\tfrac12\\Omega\\sin2\\theta\\sin\\beta\\big)"
   "+\\dot\\theta\\dot\\beta\\sin2\\theta-2\\Omega\\dot\\theta\\cos^2\\theta\\sin\\beta-2\\Omega^2\\cos^2\\theta\\sin2\\beta\\qquad(22)")
eq("M_e=\\frac{(m_1^0-\\rho L)(m_2+\\rho L)}{M},\\quad v_e=\\frac{(m_1^0-\\rho L)(m_2+\\rho L/2)}{M},\\quad "
   "J_e=\\frac{L^2(12m_1^0m_2-8L\\rho m_2+4L\\rho m_1^0-3L^2\\rho^2)}{12M},\\quad "
   "R_e=\\frac{\\rho\\dot L^2(m_1^0-m_2-2\\rho L)}{2M}.")
md()

md("## 11. List of checks")
md()
md("| # | check | status | method | max numeric residual |")
md("|---|-------|--------|--------|----------------------|")
for i, (n, ok, meth, nerr) in enumerate(CHECKS, 1):
    nm = n.replace("|", "\\|")
    md(f"| {i} | {nm} | {'pass' if ok else '**FAIL**'} | {meth} | {float(nerr):.1e} |")
md()

with open(OUT_MD, "w") as fh:
    fh.write("\n".join(MD) + "\n")

print(f"\n{len(CHECKS)} checks, {N_FAIL} failed; wrote {OUT_MD}; {time.perf_counter() - START:.1f} s")
sys.exit(1 if N_FAIL else 0)

//! Time-optimal parameterisation on a path grid by reachability analysis (TOPP-RA).
//!
//! Owns the grid point (the constraints of one s: first-order caps on x = ṡ² and second-order
//! rows |a·u + b·x| ≤ 1 with u = s̈, already divided by their limits) and the two passes of
//! Pham & Pham, "A New Approach to Time-Optimal Path Parameterization Based on Reachability
//! Analysis", IEEE T-RO 34(3), 2018: backward controllable sets K_i, then a greedy forward pass.
//! Constraints use the paper's *interpolation* scheme: on [s_i, s_i+1] one u holds, and the
//! rows of both ends are imposed (the end with x_i+1 = x_i + 2Δ·u).
//!
//! With box constraints each step's 2-variable LP is solved without an LP solver
//! (notes-planning.md §3.3): each row is kept solved for u (u ∈ m·x ± w); for fixed x the
//! feasible u form [max lower lines, min upper lines];
//! g(x) = u_hi(x) − u_lo(x) is concave and piecewise linear, and K_i's upper end is its largest
//! root in [0, x_max], found by Newton steps from x_max on the active pieces (monotone, finite).
//! (0, 0) is always feasible, so K_i's lower end is 0. The forward pass reuses the rows the
//! backward pass built and imposes x_i+1 ∈ K_i+1 in closed form (u ≤ (K_i+1 − x_i)/2Δ).
//! The rows are built once per window and kept for its later solves (`Topp::resolve`: the
//! dips held, each repair, the baseline on the bound's rows) and for the next window's
//! overlap (`Topp::advance`); a re-solve after a local change redoes the passes only as far
//! as they change, bit-identical to a full solve.
//! Tests: below, and the plans of `tests/plan.rs` and `tests/programs.rs`.
//!
//! The start x_0 is the committed motion's and is never clamped into K_0: a streaming window
//! can put soft caps (a dip hold, a repair) behind its start, and a clamp would be a step of
//! ṡ in the raw profile, i.e. a step of the filtered s̈ (this was the source of jerk peaks of
//! 3–7× the limit on raster programs). Outside K_i the forward pass decelerates back into
//! K_i+1 as hard as the acceleration rows allow (the "recovery" of a start outside the
//! controllable set, Pham & Pham 2018 §IV: K_i is exactly the set from which the end can be
//! reached, so leaving it only costs the soft caps).

/// Number of second-order rows: 6 joints, X Y Z, A B C.
pub(crate) const ROWS: usize = 12;
/// First Cartesian row.
pub(crate) const CART: usize = 6;

/// The constraints at one grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GridPoint {
    /// Global path parameter.
    pub s: f64,
    /// |a·u + b·x| ≤ 1 per row (row limit folded in).
    pub a: [f64; ROWS],
    pub b: [f64; ROWS],
    /// Feed and angular caps on x.
    pub x_cart: f64,
    /// Joint velocity cap on x.
    pub x_joint: f64,
    /// Jerk-derived caps on x (geometric jerk, curvature steps).
    pub x_jerk: f64,
    /// Speed caps every jerk-limited motion along the path obeys (`Variant::BoundJerk`; the
    /// planner's own caps are `x_jerk`): the cross-track jerk's (`planner::normal_jerk_cap`,
    /// exact where the curvature is zero, at the ends of corner blends), the braking curve's
    /// next to stops that are not reversals (`planner::stop_cap`) and next to the rests of
    /// the directions across a corner's lines (`planner::rest_cap`), the crests a line has
    /// room for between its ends' caps (`planner::crest_cap`), and the speed a curling
    /// stretch holds a motion near (`planner::curl_cap`).
    pub x_jbound: f64,
    /// Caps of the envelope only: a blend's share of the feed, then those the profile repair
    /// adds.
    pub x_repair: f64,
    /// Caps from the dip erosion of this window (already include the margin).
    pub x_erode: f64,
    /// Share of the acceleration rows the envelope may use here (lowered by jerk repairs:
    /// the filter's s⃛ scales with the spread of s̈, not with the speed).
    pub a_scale: f64,
    /// A stop here (x = 0), then a dwell of `dwell` s.
    pub stop: bool,
    /// A repair lowered `x_repair` here (`erode` does not hold its dip).
    pub repaired: bool,
    pub dwell: f64,
    /// Index of the grid point's source line (for errors/reports).
    pub line: u32,
}

/// Which limits a pass uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Variant {
    /// The planner's envelope: every limit scaled by the margins, all caps.
    Envelope { v: f64, a: f64 },
    /// T*₂: every velocity and acceleration limit exactly, no jerk caps.
    Bound,
    /// T*₂ with the caps `x_jbound` that every jerk-limited motion obeys: a lower bound of
    /// any plan under the jerk limits too, and at least T*₂.
    BoundJerk,
    /// Cartesian limits only (feed, axis accelerations, angles), no joint rows.
    Cartesian,
}

impl Variant {
    fn xmax(&self, p: &GridPoint) -> f64 {
        if p.stop {
            return 0.0;
        }
        match *self {
            Variant::Envelope { .. } => self.own_cap(p).min(p.x_erode),
            Variant::Bound => p.x_cart.min(p.x_joint),
            Variant::BoundJerk => p.x_cart.min(p.x_joint).min(p.x_jbound),
            Variant::Cartesian => p.x_cart,
        }
    }
    /// The envelope's own caps on x at `p`, without the holds of `erode` (infinite for the
    /// other variants).
    fn own_cap(&self, p: &GridPoint) -> f64 {
        match *self {
            Variant::Envelope { v, .. } => {
                p.x_cart.min(p.x_joint).min(p.x_jerk).min(p.x_repair) * (v * v)
            }
            _ => f64::INFINITY,
        }
    }
    fn rows(&self) -> (usize, f64) {
        match *self {
            Variant::Envelope { a, .. } => (0, a),
            Variant::Bound | Variant::BoundJerk => (0, 1.0),
            Variant::Cartesian => (CART, 1.0),
        }
    }
    fn scale(&self, p: &GridPoint) -> f64 {
        match self {
            Variant::Envelope { .. } => p.a_scale,
            _ => 1.0,
        }
    }
}

/// A two-sided row |α·u + β·x| ≤ γ solved for u: u ∈ m·x ± w with m = −β/α, w = γ/|α|
/// (rows with α = 0 are x caps). Solving once when the row is built spares u_range a
/// division per row and bound (it is evaluated several times per interval).
#[derive(Debug, Clone, Copy)]
struct Row {
    m: f64,
    w: f64,
}

/// The rows of interval i in (u, x_i) for every row k (joints first, then `CART`…), appended
/// to `buf`; returns where the Cartesian rows start in `buf` and the x-only upper bounds from
/// rows with α = 0 among the joint and among the Cartesian rows.
fn interval(
    p: &GridPoint,
    q: &GridPoint,
    delta: f64,
    cp: f64,
    cq: f64,
    buf: &mut Vec<Row>,
) -> (usize, f64, f64) {
    let mut xcap = [f64::INFINITY; 2];
    let mut cart = buf.len();
    let mut block = buf.len();
    for k in 0..ROWS {
        if k == CART {
            cart = buf.len();
            block = cart;
        }
        if p.a[k] == 0.0 && p.b[k] == 0.0 && q.a[k] == 0.0 && q.b[k] == 0.0 {
            continue; // e.g. the angle rows of a move without rotation
        }
        let cap = &mut xcap[usize::from(k >= CART)];
        let mut row = |al: f64, be: f64, ga: f64| {
            // A row with |α| ≤ 10⁻¹² (an axis the path crosses at right angles on an arc:
            // α = p′ₓ/A ≈ 10⁻²⁰) is its x cap: as u ∈ m·x ± w its bounds near the cap were the
            // difference of two numbers of 10²¹, whose rounding (±10⁵) decided whether the
            // profile could accelerate there (an ulp in w changed the bound T*₂ of a corpus
            // window by 3·10⁻⁴). As a cap, its α·u is ≤ 10⁻⁷ of its limit for any u the other
            // rows allow. The threshold does not depend on γ: `rebuild` keeps the row count.
            if al.abs() > 1e-12 {
                let r = Row {
                    m: -be / al,
                    w: ga / al.abs(),
                };
                // A row of the same slope as the one before it: only the narrower of the two
                // can bound u, and where both tie the one before was the first to (u_range
                // takes the first of equal bounds), so one row of the smaller w gives the
                // same range and slopes. On a line every Cartesian row has m = 0: 18 rows
                // per interval became 13.
                let len = buf.len();
                match buf.last_mut() {
                    Some(last) if len > block && last.m == r.m => {
                        last.w = last.w.min(r.w);
                    }
                    _ => buf.push(r),
                }
            } else if be != 0.0 {
                *cap = cap.min(ga / be.abs());
            }
        };
        // At s_i: a·u + b·x; at s_i+1: a′·u + b′·(x + 2Δu).
        row(p.a[k], p.b[k], cp);
        row(q.a[k] + 2.0 * delta * q.b[k], q.b[k], cq);
    }
    (cart, xcap[0], xcap[1])
}

/// Where interval i's rows are (`rows[a..b]`, its Cartesian rows from `cart`), the x caps of
/// its rows with α = 0 (joint rows, Cartesian rows) and the row limits it was built with.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    a: u32,
    cart: u32,
    b: u32,
    xcap_joint: f64,
    xcap_cart: f64,
    cp: f64,
    cq: f64,
}

impl Span {
    /// The rows and x cap a pass with rows from `first` uses.
    fn rows<'r>(&self, rows: &'r [Row], first: usize) -> (&'r [Row], f64) {
        if first >= CART {
            (&rows[self.cart as usize..self.b as usize], self.xcap_cart)
        } else {
            (
                &rows[self.a as usize..self.b as usize],
                self.xcap_joint.min(self.xcap_cart),
            )
        }
    }
}

/// u range at x from the rows: (lower, upper, slope of the active lower, slope of the
/// active upper).
#[inline]
fn u_range(rows: &[Row], x: f64) -> (f64, f64, f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut sl, mut sh) = (0.0, 0.0);
    for r in rows {
        let c = r.m * x;
        if c + r.w < hi {
            hi = c + r.w;
            sh = r.m;
        }
        if c - r.w > lo {
            lo = c - r.w;
            sl = r.m;
        }
    }
    (lo, hi, sl, sh)
}

/// The rows' u range at x without the slopes: the same bounds as `u_range` (a bound is the
/// smallest or largest of the rows' values either way), a loop without the dependent slope
/// moves; the slopes are only needed for the Newton steps of `max_x`, rarely taken.
#[inline]
fn u_bounds(rows: &[Row], x: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        let c = r.m * x;
        let (a, b) = (c + r.w, c - r.w);
        if a < hi {
            hi = a;
        }
        if b > lo {
            lo = b;
        }
    }
    (lo, hi)
}

/// The rows' u range at x (`u_range`) narrowed by 0 ≤ x + 2Δu ≤ K_i+1.hi, `next` = (2Δ,
/// K_i+1.hi).
#[inline]
fn with_next(
    (mut lo, mut hi, mut sl, mut sh): (f64, f64, f64, f64),
    x: f64,
    (d2, h1): (f64, f64),
) -> (f64, f64, f64, f64) {
    let m = -1.0 / d2;
    if (h1 - x) / d2 < hi {
        hi = (h1 - x) / d2;
        sh = m;
    }
    if -x / d2 > lo {
        lo = -x / d2;
        sl = m;
    }
    (lo, hi, sl, sh)
}

/// The rows' u range (lower, upper) at one x, kept from the backward pass for the forward one
/// (which needs it at x_i: on the envelope's upper edge that is the x K_i's end was found at).
#[derive(Debug, Clone, Copy)]
struct Seen {
    x: f64,
    lo: f64,
    hi: f64,
}

impl Seen {
    const NONE: Seen = Seen {
        x: f64::NAN,
        lo: 0.0,
        hi: 0.0,
    };
}

/// Largest x ∈ [0, min(x_max, xcap)] with a feasible u (the upper end of K_i), and the rows'
/// u range there if it was evaluated at that x.
fn max_x(rows: &[Row], xcap: f64, next: (f64, f64), x_max: f64) -> (f64, Seen) {
    let mut x = x_max.min(xcap).max(0.0);
    for _ in 0..64 {
        let (lo_r, hi_r) = u_bounds(rows, x);
        let (lo, hi, _, _) = with_next((lo_r, hi_r, 0.0, 0.0), x, next);
        let g = hi - lo;
        if g >= -1e-12 * (1.0 + hi.abs().max(lo.abs())) {
            return (
                x,
                Seen {
                    x,
                    lo: lo_r,
                    hi: hi_r,
                },
            );
        }
        let (lo, hi, sl, sh) = with_next(u_range(rows, x), x, next);
        let g = hi - lo;
        // g ≤ the linear piece through the active pair, whose root bounds K's end from above.
        let slope = sh - sl;
        if slope >= 0.0 {
            return (0.0, Seen::NONE);
        }
        let nx = x - g / slope;
        if nx.is_nan() || nx >= x || nx <= 0.0 {
            return (nx.clamp(0.0, x), Seen::NONE);
        }
        x = nx;
    }
    (x, Seen::NONE)
}

/// Reusable buffers of the passes.
#[derive(Debug, Default)]
pub(crate) struct Topp {
    half: Vec<Row>,
    /// The rows of every interval (`span[i]` into `rows`), built once per grid and reused by
    /// both passes and by every later `resolve` on it (building them was a third of a solve,
    /// and a window was solved 4–6 times: envelope, dips held, repairs, bound, baseline).
    rows: Vec<Row>,
    span: Vec<Span>,
    /// Per interval, the rows' u range where the backward pass last evaluated them.
    seen: Vec<Seen>,
    /// How many of the intervals in `span` are the first ones of the next `solve`'s grid
    /// (`advance`).
    carried: usize,
    /// The variant of the last pass (a `resolve` under another one redoes both passes).
    last: Option<Variant>,
    /// Upper ends of the controllable sets.
    pub hi: Vec<f64>,
    /// The profile x_i = ṡ_i².
    pub x: Vec<f64>,
    /// s̈ on each interval.
    pub u: Vec<f64>,
    /// The last forward pass had to leave the rows (a stop ahead that x_i could not brake
    /// for, or rows with no u at x_i): a raw s̈ beyond the limits, a jerk step after the
    /// filter. A repair that weakens the braking near a window's committed start can cause
    /// it (`Planner::plan_window` undoes such a repair).
    pub forced: bool,
}

impl Topp {
    /// Plans x over `grid` from x_0 = `x0` to a stop at the last point.
    pub fn solve(&mut self, grid: &[GridPoint], variant: Variant, x0: f64) {
        let n = grid.len();
        let (_, c) = variant.rows();
        let carried = std::mem::take(&mut self.carried).min(n.saturating_sub(1));
        self.span.truncate(carried);
        self.rows
            .truncate(self.span.last().map_or(0, |sp| sp.b as usize));
        // The intervals carried over from the last window: rebuilt only where their row
        // limits changed (in place, as `resolve` does).
        self.rebuild(grid, variant, 0..carried);
        for i in carried..n.saturating_sub(1) {
            let (p, q) = (&grid[i], &grid[i + 1]);
            let delta = q.s - p.s;
            let (cp, cq) = (c * variant.scale(p), c * variant.scale(q));
            let a = self.rows.len();
            let (cart, xcap_joint, xcap_cart) = if delta > 0.0 {
                interval(p, q, delta, cp, cq, &mut self.rows)
            } else {
                (a, f64::INFINITY, f64::INFINITY)
            };
            self.span.push(Span {
                a: a as u32,
                cart: cart as u32,
                b: self.rows.len() as u32,
                xcap_joint,
                xcap_cart,
                cp,
                cq,
            });
        }
        self.fresh_passes(grid, variant, x0, usize::MAX);
    }

    /// `solve` under `variant` (whose rows have limit 1: `Bound`, `Cartesian`) with the rows of
    /// `main`, the last solve on the same grid: a row |α·u + β·x| ≤ c becomes u ∈ m·x ± w with
    /// w = c/|α|, so dividing w by c gives the row of limit 1 (and the same rows merge, as
    /// merging compares slopes only). Intervals whose two ends have different limits are
    /// built again. Building the rows was a quarter of the bound's and baseline's cost; the
    /// rescaled rows differ from freshly built ones by an ulp. The forward pass stops at
    /// point `end`, as in `resolve`.
    pub fn solve_with_rows_of(
        &mut self,
        main: &Topp,
        grid: &[GridPoint],
        variant: Variant,
        x0: f64,
        end: usize,
    ) {
        let n = grid.len();
        debug_assert_eq!(main.span.len(), n.saturating_sub(1));
        debug_assert_eq!(variant.rows().1, 1.0);
        self.carried = 0;
        self.rows.clear();
        self.span.clear();
        for (i, sp) in main.span.iter().enumerate() {
            let a = self.rows.len();
            let (p, q) = (&grid[i], &grid[i + 1]);
            let delta = q.s - p.s;
            let (cart, xcap_joint, xcap_cart) = if delta <= 0.0 {
                (a, f64::INFINITY, f64::INFINITY)
            } else if sp.cp == sp.cq && sp.cp > 0.0 {
                let k = 1.0 / sp.cp;
                let rows = &main.rows[sp.a as usize..sp.b as usize];
                self.rows
                    .extend(rows.iter().map(|r| Row { m: r.m, w: r.w * k }));
                (
                    a + (sp.cart - sp.a) as usize,
                    sp.xcap_joint * k,
                    sp.xcap_cart * k,
                )
            } else {
                interval(p, q, delta, 1.0, 1.0, &mut self.rows)
            };
            self.span.push(Span {
                a: a as u32,
                cart: cart as u32,
                b: self.rows.len() as u32,
                xcap_joint,
                xcap_cart,
                cp: 1.0,
                cq: 1.0,
            });
        }
        self.fresh_passes(grid, variant, x0, end);
    }

    /// Both passes from scratch on the rows just built.
    fn fresh_passes(&mut self, grid: &[GridPoint], variant: Variant, x0: f64, end: usize) {
        let n = grid.len();
        self.hi.clear();
        self.hi.resize(n, 0.0);
        self.seen.clear();
        self.seen.resize(n.saturating_sub(1), Seen::NONE);
        self.x.clear();
        self.x.resize(n, 0.0);
        self.u.clear();
        self.u.resize(n.saturating_sub(1), 0.0);
        self.last = None;
        self.passes(grid, variant, x0, 0..n, end);
    }

    /// Whether the last solution, under `Variant::Bound` from a start inside K_0, leaves every
    /// joint row and cap at least `margin` below its limit on every interval. Then it is also
    /// the Cartesian-only solution from the same start: that one is ≥ it everywhere, and if it
    /// were above it somewhere, a small step from this solution towards it would satisfy the
    /// slack joint limits too (the constraints are linear in (x, u) on each interval) and be
    /// faster than the time-optimal profile under all limits.
    pub fn joints_slack(&self, grid: &[GridPoint], margin: f64) -> bool {
        let lim = 1.0 - margin;
        let n = self.x.len();
        if n == 0 || self.x[0] > self.hi[0] || self.last != Some(Variant::Bound) {
            return false;
        }
        for i in 0..n - 1 {
            let (p, q) = (&grid[i], &grid[i + 1]);
            let (x0, x1, u) = (self.x[i], self.x[i + 1], self.u[i]);
            if x0 > lim * p.x_joint || x0 > lim * self.span[i].xcap_joint {
                return false;
            }
            for k in 0..CART {
                if (p.a[k] * u + p.b[k] * x0).abs() > lim || (q.a[k] * u + q.b[k] * x1).abs() > lim
                {
                    return false;
                }
            }
        }
        true
    }

    /// Plans x again on the grid of the last `solve`, where only the caps (`x_repair`,
    /// `x_erode`) and `a_scale` of the points in `dirty` changed (or the variant): the rows of
    /// the intervals whose row limits changed are rebuilt, the others reused, and the passes
    /// redo only what those points can change (the backward pass down to where K_i comes out
    /// as before, the forward pass from there until x_i does) and the forward pass only up to
    /// point `end` (x and u past it are left as they were: the Cartesian-only baseline needs
    /// only a window's committed part). Bit-identical to `solve` up to `end`.
    pub fn resolve(
        &mut self,
        grid: &[GridPoint],
        variant: Variant,
        x0: f64,
        dirty: std::ops::Range<usize>,
        end: usize,
    ) {
        let n = grid.len();
        debug_assert_eq!(self.span.len(), n.saturating_sub(1));
        let dirty = if self.last == Some(variant) {
            dirty.start.min(n)..dirty.end.min(n)
        } else {
            0..n
        };
        self.rebuild(
            grid,
            variant,
            dirty.start.saturating_sub(1)..dirty.end.min(n.saturating_sub(1)),
        );
        self.passes(grid, variant, x0, dirty, end);
    }

    /// The next `solve` is on this grid without its first `k` points (a streaming window
    /// committed them) and with points appended: the rows of the intervals both grids share
    /// are kept (a window overlaps the next by its `reserve`: a third of its intervals).
    pub fn advance(&mut self, k: usize) {
        if k >= self.span.len() {
            self.carried = 0;
            return;
        }
        let off = self.span[k].a;
        self.span.drain(..k);
        for sp in &mut self.span {
            sp.a -= off;
            sp.cart -= off;
            sp.b -= off;
        }
        self.rows.drain(..off as usize);
        self.carried = self.span.len();
    }

    /// Rebuilds the rows of the intervals in `range` whose row limits changed.
    fn rebuild(&mut self, grid: &[GridPoint], variant: Variant, range: std::ops::Range<usize>) {
        let (_, c) = variant.rows();
        for i in range {
            let (p, q) = (&grid[i], &grid[i + 1]);
            let (cp, cq) = (c * variant.scale(p), c * variant.scale(q));
            let sp = &mut self.span[i];
            if sp.cp.to_bits() == cp.to_bits() && sp.cq.to_bits() == cq.to_bits() {
                continue;
            }
            (sp.cp, sp.cq) = (cp, cq);
            if q.s - p.s <= 0.0 {
                continue; // no rows
            }
            // The number of rows does not depend on their limits: rebuilt in place.
            self.half.clear();
            let (cart, xcap_joint, xcap_cart) = interval(p, q, q.s - p.s, cp, cq, &mut self.half);
            self.rows[sp.a as usize..sp.b as usize].copy_from_slice(&self.half);
            (sp.cart, sp.xcap_joint, sp.xcap_cart) = (sp.a + cart as u32, xcap_joint, xcap_cart);
        }
    }

    /// The backward and forward passes, for a change of the points in `dirty` since the last
    /// passes (all of them after `solve` or a change of variant); the forward pass up to
    /// point `end`.
    fn passes(
        &mut self,
        grid: &[GridPoint],
        variant: Variant,
        x0: f64,
        dirty: std::ops::Range<usize>,
        end: usize,
    ) {
        let n = grid.len();
        if n == 0 {
            return;
        }
        let full = self.last != Some(variant);
        self.last = Some(variant);
        let (first, _) = variant.rows();
        // Backward pass: K_{n−1} = {0}; K_i from K_{i+1}. Interval i depends on points i and
        // i + 1 and on K_{i+1}: above the dirty points nothing changes, below them K_i does
        // only while K_{i+1} did.
        let top = if full { n - 1 } else { dirty.end.min(n - 1) };
        // The first and last interval whose forward step may differ.
        let (mut f0, mut f1) = (usize::MAX, 0);
        let mut next_changed = false;
        for i in (0..top).rev() {
            if !full && i + 1 < dirty.start && !next_changed {
                break;
            }
            let old = self.hi[i];
            let (p, q) = (&grid[i], &grid[i + 1]);
            let delta = q.s - p.s;
            let xm = variant.xmax(p);
            (self.hi[i], self.seen[i]) = if xm <= 0.0 || delta <= 0.0 {
                let hi = if delta <= 0.0 {
                    self.hi[i + 1].min(xm)
                } else {
                    0.0
                };
                (hi, Seen::NONE)
            } else {
                let (rows, xcap) = self.span[i].rows(&self.rows, first);
                // With 0 ≤ x + 2Δu ≤ K_{i+1}.hi.
                max_x(rows, xcap, (2.0 * delta, self.hi[i + 1]), xm)
            };
            next_changed = old.to_bits() != self.hi[i].to_bits();
            if i + 1 >= dirty.start {
                // Its rows may have been rebuilt.
                f0 = f0.min(i);
                f1 = f1.max(i);
            }
            if next_changed && i > 0 {
                f0 = f0.min(i - 1);
                f1 = f1.max(i - 1);
            }
        }
        if full {
            (f0, f1) = (0, n - 1);
        }
        // Forward pass: the largest u keeping x_{i+1} controllable.
        // x_0 is where the committed motion stands: never clamped (a jump of ṡ in the raw
        // profile is a step of the filtered s̈, i.e. unbounded jerk). A start above K_0 (caps
        // a new window's dip hold or repair put behind it) decelerates back into the
        // controllable sets as hard as the acceleration rows allow, below.
        self.x[0] = if grid[0].stop { 0.0 } else { x0.max(0.0) };
        self.forced = false;
        for i in f0..(n - 1).min(end) {
            let (p, q) = (&grid[i], &grid[i + 1]);
            let delta = q.s - p.s;
            let xi = self.x[i];
            let old = self.x[i + 1];
            if delta <= 0.0 {
                self.x[i + 1] = xi.min(self.hi[i + 1]);
            } else {
                let (rows, _) = self.span[i].rows(&self.rows, first);
                let h1 = self.hi[i + 1];
                // The rows, then 0 ≤ x + 2Δu ≤ K_{i+1}.hi in closed form. Riding K_i's upper
                // end (cruising at a cap, braking into one), the backward pass has already
                // evaluated the rows at x_i: more than half the forward steps of la_peinture.
                let seen = self.seen[i];
                let (lo_r, hi_r) = if seen.x == xi {
                    (seen.lo, seen.hi)
                } else {
                    u_bounds(rows, xi)
                };
                let lo = lo_r.max(-xi / (2.0 * delta));
                let hi = hi_r.min((h1 - xi) / (2.0 * delta));
                let xn = if hi >= lo {
                    (xi + 2.0 * delta * hi).clamp(0.0, h1)
                } else {
                    // Outside K_i: the rows alone (without x_i+1 ∈ K_i+1) give the u range;
                    // head for K_i+1 as fast as they allow, and only a stop ahead forces the
                    // rest.
                    let want = (h1 - xi) / (2.0 * delta);
                    // Forced: beyond the rows by more than rounding (a time-optimal stop brakes
                    // at their edge and lands here by a last-bit excess).
                    let slack = 1e-6 * lo_r.abs().max(hi_r.abs());
                    let u = if lo_r <= hi_r {
                        want.max(lo_r).min(hi_r)
                    } else {
                        self.forced |= lo_r > hi_r + slack;
                        0.5 * (lo + hi)
                    };
                    let xn = (xi + 2.0 * delta * u).max(0.0);
                    if q.stop {
                        self.forced |= -xi / (2.0 * delta) < lo_r - slack;
                        0.0
                    } else {
                        xn
                    }
                };
                self.u[i] = (xn - xi) / (2.0 * delta);
                self.x[i + 1] = xn;
            }
            // Past the last changed interval, an unchanged x_i+1 leaves the rest as it was.
            if i >= f1 && old.to_bits() == self.x[i + 1].to_bits() {
                break;
            }
        }
    }

    /// Duration of intervals [0, k) of the last solution (dwells not included).
    pub fn duration(&self, grid: &[GridPoint], k: usize) -> f64 {
        self.duration_of(grid, 0..k)
    }

    /// Duration of the intervals in `range` of the last solution (dwells not included).
    pub fn duration_of(&self, grid: &[GridPoint], range: std::ops::Range<usize>) -> f64 {
        let mut t = 0.0;
        for i in range.start..range.end.min(grid.len().saturating_sub(1)) {
            t += interval_time(grid[i + 1].s - grid[i].s, self.x[i], self.x[i + 1]);
        }
        t
    }
}

/// Holds the profile at every dip (a point below a neighbour and not above the other) for
/// about T: the filter averages ṡ over T, so a V-shaped dip would be filled in by ≈ A·T/4;
/// capping the profile at the dip's value over ±0.55·ṡ·T gives it a flat bottom of ≥ T
/// (plateau edges are dips too), T = `window(j)` at dip j, the filter's window there. Writes
/// `x_erode`; `x` is a solution on `grid`. Returns
/// whether a cap fell below `x`, and the points whose caps it wrote (for `Topp::resolve`).
pub(crate) fn erode(
    grid: &mut [GridPoint],
    x: &[f64],
    window: impl Fn(usize) -> f64,
    variant: Variant,
) -> (bool, std::ops::Range<usize>) {
    let mut changed = false;
    let n = x.len().min(grid.len());
    let mut wrote = n..0; // empty until a cap is written
    for j in 0..n {
        let xl = if j > 0 { x[j - 1] } else { f64::INFINITY };
        let xr = if j + 1 < n { x[j + 1] } else { f64::INFINITY };
        let xj = x[j];
        let dip = xj <= xl && xj <= xr && (xj < xl || xj < xr);
        // A point held down by its own cap (not by a ramp into a stop) and lower than a
        // neighbour: the averaged motion must not exceed it either (a micro-blend's caps
        // rise towards its ends; holding only its lowest point let the filter reach 2× the
        // caps there and the knots' jerk checks repaired 600 windows of a raster program).
        // Any cap of its own, the feed's too: a blend's feed cap F/|p′| rises towards its
        // middle, and averaged over T the ṡ of that bump took the feed past its limit where
        // |p′| grows again (flowsnake.ngc, 60° and 120° turns at 0.17 mm/s: 42 repair rounds
        // lowering every window; holding the jerk caps only, 265.9 s against 254.6 s, and on
        // the 74 corpus programs 8 % more repair rounds, geometric mean of durations +0.07 %).
        let capped = xj >= (1.0 - 1e-9) * variant.own_cap(&grid[j]) && (xj < xl || xj < xr);
        if !(xj > 0.0 && (dip || capped)) {
            continue;
        }
        // A cap a repair lowered is the planner's own, and the knots of the window that set it
        // passed with its dip unheld. Holding it in a later window that overlaps that one
        // braked from the committed start harder than that window had verified, and the
        // knots just after the commit, whose filter still averages committed raw profile,
        // failed past repair (LHchips4: 7 knots, each repair lowering the same first point).
        if grid[j].repaired {
            continue;
        }
        let r = 0.55 * xj.sqrt() * window(j);
        let sj = grid[j].s;
        let mut i = j;
        while i > 0 && sj - grid[i - 1].s <= r {
            i -= 1;
            changed |= x[i] > xj;
            grid[i].x_erode = grid[i].x_erode.min(xj);
        }
        wrote.start = wrote.start.min(i);
        let mut i = j + 1;
        while i < n && grid[i].s - sj <= r {
            changed |= x[i] > xj;
            grid[i].x_erode = grid[i].x_erode.min(xj);
            i += 1;
        }
        wrote.end = wrote.end.max(i);
    }
    (changed, wrote)
}

/// Time over Δ with constant s̈ from ṡ² = x0 to x1: 2Δ/(ṡ0 + ṡ1).
pub(crate) fn interval_time(delta: f64, x0: f64, x1: f64) -> f64 {
    let v = x0.max(0.0).sqrt() + x1.max(0.0).sqrt();
    if delta <= 0.0 {
        0.0
    } else if v > 0.0 {
        2.0 * delta / v
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line of unit-speed parameter with one acceleration row (|u| ≤ A) and a speed
    /// cap V: the optimum is the trapezoid, T = L/V + V/A.
    fn line(n: usize, len: f64, v: f64, acc: f64) -> Vec<GridPoint> {
        (0..=n)
            .map(|i| {
                let mut a = [0.0; ROWS];
                a[CART] = 1.0 / acc;
                GridPoint {
                    s: len * i as f64 / n as f64,
                    a,
                    b: [0.0; ROWS],
                    x_cart: v * v,
                    x_joint: f64::INFINITY,
                    x_jerk: f64::INFINITY,
                    x_jbound: f64::INFINITY,
                    x_repair: f64::INFINITY,
                    repaired: false,
                    x_erode: f64::INFINITY,
                    a_scale: 1.0,
                    stop: i == 0 || i == n,
                    dwell: 0.0,
                    line: 1,
                }
            })
            .collect()
    }

    #[test]
    fn trapezoid_is_time_optimal() {
        for variant in [Variant::Bound, Variant::Cartesian] {
            let g = line(1000, 100.0, 50.0, 1000.0);
            let mut t = Topp::default();
            t.solve(&g, variant, 0.0);
            let dur = t.duration(&g, g.len());
            let want = 100.0 / 50.0 + 50.0 / 1000.0;
            // The discrete optimum can only be slower, by at most the one interval where the
            // switch from accelerating to cruising falls between grid points.
            assert!(
                dur >= want - 1e-12 && dur <= want + 0.1 / 50.0 * 0.05,
                "{dur} vs {want}"
            );
            assert!(t.u.iter().all(|u| u.abs() <= 1000.0 * (1.0 + 1e-12)));
        }
    }

    /// A start at speed that the rows can brake to the stop ahead is not forced; the same start
    /// with the braking at a tenth (a repair's lowered `a_scale`) is, and says so.
    #[test]
    fn a_stop_out_of_braking_reach_is_reported() {
        let variant = Variant::Envelope { v: 1.0, a: 1.0 };
        // 10 mm to a stop at 1000 mm/s²: 100 mm/s needs 5 mm, 10 mm at 100 mm/s².
        let mut g = line(100, 10.0, 100.0, 1000.0);
        g[0].stop = false;
        let mut t = Topp::default();
        t.solve(&g, variant, 100.0 * 100.0);
        assert!(!t.forced);
        assert!(t.u.iter().all(|u| u.abs() <= 1000.0 * (1.0 + 1e-9)));
        for p in &mut g {
            p.a_scale = 0.1;
        }
        t.solve(&g, variant, 100.0 * 100.0);
        assert!(t.forced);
    }

    /// 60 mm whose Cartesian rows vary along it, with stops at both ends and in the middle.
    fn wavy() -> Vec<GridPoint> {
        let mut g = line(600, 60.0, 80.0, 2000.0);
        for (i, p) in g.iter_mut().enumerate() {
            let f = i as f64;
            p.b[CART + 1] = 1e-6 * (0.05 * f).sin();
            p.a[CART + 2] = 1e-4 * (0.03 * f).cos();
            p.stop = i == 0 || i == 600 || i == 300;
        }
        g
    }

    /// A re-solve after local cap and `a_scale` changes (and after `advance`) equals a fresh
    /// solve bit for bit: the planner relies on it to keep its output unchanged.
    #[test]
    fn resolve_equals_a_fresh_solve() {
        let mut g = wavy();
        for (i, p) in g.iter_mut().enumerate() {
            p.x_jerk = 5000.0 + 3000.0 * (0.02 * i as f64).sin();
        }
        let variant = Variant::Envelope { v: 0.999, a: 0.995 };
        let same = |a: &Topp, b: &Topp| {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(bits(&a.u), bits(&b.u));
            assert_eq!(bits(&a.hi), bits(&b.hi));
        };
        let mut t = Topp::default();
        t.solve(&g, variant, 100.0);
        for (lo, hi, cap, scale) in [
            (100, 140, 900.0, 1.0),
            (20, 25, 10.0, 0.8),
            (400, 420, 2500.0, 1.0),
            (350, 351, 1.0, 0.5),
            (590, 600, 50.0, 1.0),
        ] {
            for p in &mut g[lo..hi] {
                p.x_erode = p.x_erode.min(cap);
                p.a_scale *= scale;
            }
            t.resolve(&g, variant, 100.0, lo..hi, usize::MAX);
            let mut fresh = Topp::default();
            fresh.solve(&g, variant, 100.0);
            same(&t, &fresh);
        }
        // The next window: the first 250 points committed, 100 appended.
        t.advance(250);
        let mut next: Vec<GridPoint> = g[250..].to_vec();
        let more = line(100, 10.0, 80.0, 2000.0);
        next.extend(more[1..].iter().map(|p| GridPoint {
            s: p.s + 60.0,
            ..*p
        }));
        t.solve(&next, variant, 50.0);
        let mut fresh = Topp::default();
        fresh.solve(&next, variant, 50.0);
        same(&t, &fresh);
    }

    /// The bound solved on the envelope's rows rescaled to limit 1 (`solve_with_rows_of`, as
    /// `Planner::figures` does) equals the bound solved on its own rows to rounding, also
    /// where `a_scale` differs between an interval's ends (rebuilt) and with the forward pass
    /// stopped early (`end`).
    #[test]
    fn bound_on_the_envelope_rows_equals_a_fresh_bound() {
        let mut g = wavy();
        for (i, p) in g.iter_mut().enumerate() {
            let f = i as f64;
            p.a[1] = 2e-4 * (0.01 * f).sin();
            p.b[1] = 3e-6 * (0.02 * f).cos();
            if (200..260).contains(&i) {
                p.a_scale = if i % 2 == 0 { 0.8 } else { 0.5 };
            }
        }
        let mut main = Topp::default();
        main.solve(&g, Variant::Envelope { v: 0.999, a: 0.995 }, 100.0);
        for (variant, end) in [
            (Variant::Bound, 600),
            (Variant::Bound, 420),
            (Variant::Cartesian, 600),
        ] {
            let mut shared = Topp::default();
            shared.solve_with_rows_of(&main, &g, variant, 100.0, end);
            let mut fresh = Topp::default();
            fresh.solve(&g, variant, 100.0);
            for i in 0..=end {
                let (a, b) = (shared.x[i], fresh.x[i]);
                assert!(
                    (a - b).abs() <= 1e-12 * b.max(1.0),
                    "{variant:?} x[{i}] {a} vs {b}"
                );
            }
            let (a, b) = (shared.duration(&g, end), fresh.duration(&g, end));
            assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
        }
    }

    /// A row whose α is a rounding residue (an axis crossed at right angles on an arc) acts
    /// as its x cap: the solution does not depend on the residue's value or sign.
    #[test]
    fn a_row_with_a_vanishing_alpha_is_a_cap() {
        let solve = |alpha: f64| {
            let mut g = line(200, 20.0, 200.0, 3000.0);
            for p in &mut g[90..110] {
                p.a[CART + 1] = alpha;
                p.b[CART + 1] = 1.0 / 15_000.0; // ṡ² ≤ 15 000, as A/κ of an arc
            }
            let mut t = Topp::default();
            t.solve(&g, Variant::Bound, 0.0);
            t.x
        };
        let exact = solve(0.0);
        for alpha in [1e-20, -3e-18, 7e-15] {
            for (i, (a, b)) in solve(alpha).iter().zip(&exact).enumerate() {
                // (The row at the interval's far end, α + 2Δβ, moves by the residue itself.)
                assert!((a - b).abs() <= 1e-9 * b, "α = {alpha}: x[{i}] {a} vs {b}");
            }
        }
    }

    /// `joints_slack` says true exactly when the Cartesian-only solution is the bound's: with a
    /// joint acceleration row at half the Cartesian one's reach it is slack; at twice, binding.
    #[test]
    fn joints_slack_only_where_the_cartesian_plan_is_the_bound() {
        for (joint_acc, slack) in [(4000.0, true), (1000.0, false)] {
            let mut g = line(500, 50.0, 60.0, 2000.0);
            for p in &mut g {
                p.a[2] = 1.0 / joint_acc;
            }
            let mut t = Topp::default();
            t.solve(&g, Variant::Bound, 0.0);
            let (bound, x_bound) = (t.duration(&g, g.len()), t.x.clone());
            assert_eq!(t.joints_slack(&g, 1e-6), slack, "joint limit {joint_acc}");
            let mut c = Topp::default();
            c.solve(&g, Variant::Cartesian, 0.0);
            let same = x_bound
                .iter()
                .zip(&c.x)
                .all(|(a, b)| (a - b).abs() <= 1e-9 * b.max(1.0));
            assert_eq!(same, slack, "bound {bound} vs {}", c.duration(&g, g.len()));
        }
    }

    #[test]
    fn triangle_when_too_short_to_cruise() {
        let g = line(400, 1.0, 50.0, 1000.0);
        let mut t = Topp::default();
        t.solve(&g, Variant::Bound, 0.0);
        // Accelerate over half, decelerate over half: T = 2·√(L/A).
        let want = 2.0 * (1.0f64 / 1000.0).sqrt();
        assert!((t.duration(&g, g.len()) - want).abs() < 1e-9);
    }

    #[test]
    fn quadratic_row_caps_speed_like_centripetal_acceleration() {
        // |b·x| ≤ 1 with b = κ/A: ṡ² ≤ A/κ.
        let mut g = line(100, 10.0, 1e9, 1000.0);
        for p in &mut g {
            p.b[CART + 1] = 0.01 / 1000.0;
        }
        let mut t = Topp::default();
        t.solve(&g, Variant::Bound, 0.0);
        let peak = t.x.iter().cloned().fold(0.0, f64::max);
        assert!(peak <= 1000.0 / 0.01 * (1.0 + 1e-12));
        assert!(peak >= 0.999 * (1000.0 / 0.01f64).min(2.0 * 1000.0 * 5.0));
    }
}

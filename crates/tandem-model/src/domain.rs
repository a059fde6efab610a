//! The domain's semantics: the grid, the one step function [`Domain::resolve`], rewards
//! from events, and the robot's model of the human (Boltzmann moves, redraw, switch).
//!
//! The model builders, the simulator, the human agents and every test use these functions,
//! so the semantics of `../shared/DESIGN.md` are written down exactly once.

use crate::limits::{IntentionDist, MAX_LABELS};
use crate::scenario::{HumanType, Scenario, ScenarioError};
use crate::state::{Action, Event, Events, Intention, Observed, Status};

const NO_OBJECT: u8 = u8::MAX;

/// The tables of a `boltzmann` type whose constants differ from `[human_model]`'s.
#[derive(Clone, Debug)]
pub(crate) struct BoltzmannTables {
    pub(crate) move_probs: Vec<[f64; 5]>,
    pub(crate) redraw_weight: Vec<f64>,
}

/// How a type is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Form {
    /// Boltzmann moves; `tables` indexes `Domain::extra_tables`, `None` for `[human_model]`'s.
    Boltzmann {
        tables: Option<usize>,
        idle: f64,
        switch: f64,
    },
    /// The closest-first rule (`switch` 0) or the fickle one.
    Rule { switch: f64, noise: f64 },
    /// Uniform moves.
    Random,
}

/// A type of the domain: its scenario entry (prior normalised) and its form.
#[derive(Clone, Debug)]
pub(crate) struct TypeModel {
    pub(crate) spec: HumanType,
    pub(crate) form: Form,
}

/// A validated scenario with its precomputed tables.
#[derive(Clone, Debug)]
pub struct Domain {
    scenario: Scenario,
    width: u16,
    cells: usize,
    wall: Vec<bool>,
    /// `neighbor[c * 5 + a]`: the cell reached from c by a, or c itself (Wait, edge, wall).
    neighbor: Vec<u16>,
    object_cell: Vec<u16>,
    /// The object whose place is the cell, or `NO_OBJECT`.
    object_at: Vec<u8>,
    box_cell: u16,
    /// `dist[g * cells + c]`: shortest-path distance from c to goal g over non-wall cells;
    /// goals are the objects, then the box (index k).
    dist: Vec<u32>,
    /// `move_probs[g * cells + c]`: the model's action probabilities of a human on c heading
    /// to goal g.
    move_probs: Vec<[f64; 5]>,
    /// `redraw_weight[g * cells + c] = exp(-redraw_beta · d_g(c))` for objects g.
    redraw_weight: Vec<f64>,
    /// The robot's models of the human, priors normalised (one Boltzmann type, the
    /// scenario's `human_model`, when it lists no `[[human_types]]`).
    pub(crate) types: Vec<TypeModel>,
    /// The tables of the Boltzmann types whose constants differ from `human_model`'s.
    pub(crate) extra_tables: Vec<BoltzmannTables>,
}

impl Domain {
    /// Validates the scenario and precomputes distances and probabilities.
    pub fn new(scenario: Scenario) -> Result<Domain, ScenarioError> {
        scenario.validate()?;
        let (w, h) = (scenario.width as usize, scenario.height as usize);
        let cells = w * h;
        let idx = |x: u16, y: u16| y as usize * w + x as usize;
        let mut wall = vec![false; cells];
        for c in &scenario.walls {
            wall[idx(c.x, c.y)] = true;
        }
        let mut neighbor = vec![0u16; cells * 5];
        for c in 0..cells {
            let (x, y) = ((c % w) as i32, (c / w) as i32);
            for a in Action::ALL {
                let (nx, ny) = match a {
                    Action::North => (x, y - 1),
                    Action::South => (x, y + 1),
                    Action::East => (x + 1, y),
                    Action::West => (x - 1, y),
                    Action::Wait => (x, y),
                };
                let inside = nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h;
                let target = if inside {
                    ny as usize * w + nx as usize
                } else {
                    c
                };
                neighbor[c * 5 + a.index()] = if wall[target] { c } else { target } as u16;
            }
        }
        let object_cell: Vec<u16> = scenario
            .objects
            .iter()
            .map(|o| idx(o.x, o.y) as u16)
            .collect();
        let mut object_at = vec![NO_OBJECT; cells];
        for (i, &c) in object_cell.iter().enumerate() {
            object_at[c as usize] = i as u8;
        }
        let box_cell = idx(scenario.box_cell.x, scenario.box_cell.y) as u16;
        let k = object_cell.len();
        let goals: Vec<u16> = object_cell.iter().copied().chain([box_cell]).collect();
        let mut dist = vec![u32::MAX; (k + 1) * cells];
        for (g, &goal) in goals.iter().enumerate() {
            let d = &mut dist[g * cells..(g + 1) * cells];
            let mut queue = std::collections::VecDeque::from([goal as usize]);
            d[goal as usize] = 0;
            while let Some(c) = queue.pop_front() {
                for a in 0..4 {
                    let n = neighbor[c * 5 + a] as usize;
                    if d[n] == u32::MAX {
                        d[n] = d[c] + 1;
                        queue.push_back(n);
                    }
                }
            }
        }
        let move_probs = move_table(
            scenario.human_model.rationality,
            k,
            cells,
            &wall,
            &neighbor,
            &dist,
        );
        let redraw_weight = redraw_table(scenario.human_model.redraw_beta, k, cells, &dist);
        let mut domain = Domain {
            width: scenario.width,
            scenario,
            cells,
            wall,
            neighbor,
            object_cell,
            object_at,
            box_cell,
            dist,
            move_probs,
            redraw_weight,
            types: Vec::new(),
            extra_tables: Vec::new(),
        };
        domain.build_types();
        Ok(domain)
    }

    /// The moves' Boltzmann probabilities for rationality `beta`, for every goal and cell.
    pub(crate) fn move_table(&self, beta: f64) -> Vec<[f64; 5]> {
        move_table(
            beta,
            self.objects(),
            self.cells,
            &self.wall,
            &self.neighbor,
            &self.dist,
        )
    }

    /// The redraw weights exp(-redraw_beta · d_g(c)) for every object and cell.
    pub(crate) fn redraw_table(&self, redraw_beta: f64) -> Vec<f64> {
        redraw_table(redraw_beta, self.objects(), self.cells, &self.dist)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The number of objects k.
    #[inline]
    pub fn objects(&self) -> usize {
        self.object_cell.len()
    }

    /// The number of cells (walls included).
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// The index of cell (x, y).
    #[inline]
    pub fn cell_index(&self, x: u16, y: u16) -> u16 {
        y * self.width + x
    }

    /// The (x, y) of a cell index.
    #[inline]
    pub fn cell_xy(&self, c: u16) -> (u16, u16) {
        (c % self.width, c / self.width)
    }

    /// Whether cell c is a wall.
    pub fn is_wall(&self, c: u16) -> bool {
        self.wall[c as usize]
    }

    /// The box's cell.
    pub fn box_cell(&self) -> u16 {
        self.box_cell
    }

    /// The place of object i.
    pub fn object_cell(&self, i: usize) -> u16 {
        self.object_cell[i]
    }

    /// next(c, a): the neighbour in direction a, or c itself for Wait or a move off the grid
    /// or into a wall.
    #[inline]
    pub fn next_cell(&self, c: u16, a: Action) -> u16 {
        self.neighbor[c as usize * 5 + a.index()]
    }

    /// d_g(c) to object `goal` (or to the box when `goal` is the number of objects).
    #[inline]
    pub fn distance(&self, goal: usize, c: u16) -> u32 {
        self.dist[goal * self.cells + c as usize]
    }

    /// The initial x: both agents free at their starts, every object on the floor.
    pub fn initial(&self) -> Observed {
        let s = &self.scenario;
        Observed::new(
            self.cell_index(s.robot_start.x, s.robot_start.y),
            self.cell_index(s.human_start.x, s.human_start.y),
            &vec![Status::Floor; self.objects()],
        )
    }

    /// Whether every object is boxed.
    #[inline]
    pub fn is_terminal(&self, x: Observed) -> bool {
        x.all_boxed(self.objects())
    }

    /// Resolves one step from x, with `g` the human's intention at its start (used only to
    /// judge `TookIntended`), in the design's order: human moves, robot moves, human picks
    /// up or drops, robot picks up or drops, completion.
    pub fn resolve(
        &self,
        x: Observed,
        g: Intention,
        a_r: Action,
        a_h: Action,
    ) -> (Observed, Events) {
        let k = self.objects();
        let mut ev = Events::NONE;
        let mut x = x;
        // 1. The human moves; into the robot's current cell it stays, blocked.
        let h = x.human();
        let target = self.next_cell(h, a_h);
        let h = if target != h && target == x.robot() {
            ev.insert(Event::HumanBlocked);
            h
        } else {
            target
        };
        x = x.with_human(h);
        // 2. The robot moves; off the grid or into a wall it bumps, into the human it collides.
        let r = x.robot();
        let target = self.next_cell(r, a_r);
        let r = if a_r != Action::Wait && target == r {
            ev.insert(Event::Bump);
            r
        } else if target == h && target != r {
            ev.insert(Event::Collision);
            r
        } else {
            target
        };
        x = x.with_robot(r);
        // 3. The human picks up a floor object on its cell, or drops its load on the box.
        let human_load = x.human_load(k);
        let here = self.object_at[h as usize];
        if human_load.is_none() && here != NO_OBJECT && x.status(here as usize) == Status::Floor {
            x = x.with_status(here as usize, Status::Human);
        } else if let Some(i) = human_load
            && h == self.box_cell
        {
            x = x.with_status(i, Status::Boxed);
            ev.insert(Event::DeliveredByHuman);
        }
        // 4. The robot likewise; taking the human's intended object is a conflict.
        let robot_load = x.robot_load(k);
        let here = self.object_at[r as usize];
        if robot_load.is_none() && here != NO_OBJECT && x.status(here as usize) == Status::Floor {
            x = x.with_status(here as usize, Status::Robot);
            if g == Intention::Object(here) {
                ev.insert(Event::TookIntended);
            }
        } else if let Some(i) = robot_load
            && r == self.box_cell
        {
            x = x.with_status(i, Status::Boxed);
            ev.insert(Event::DeliveredByRobot);
        }
        // 5. Completion, once: only a step that delivered can complete.
        if (ev.contains(Event::DeliveredByHuman) || ev.contains(Event::DeliveredByRobot))
            && x.all_boxed(k)
        {
            ev.insert(Event::Completed);
        }
        (x, ev)
    }

    /// The object the robot picked up in the step from x to x', if any. `resolve` raises
    /// `TookIntended` exactly when this is the human's intention g.
    #[inline]
    pub fn robot_picked(&self, x: Observed, next: Observed) -> Option<usize> {
        (0..self.objects())
            .find(|&i| x.status(i) == Status::Floor && next.status(i) == Status::Robot)
    }

    /// The reward of a step's events: the sum of the scenario's constants.
    #[inline]
    pub fn reward(&self, ev: Events) -> f64 {
        let r = &self.scenario.rewards;
        let mut total = 0.0;
        if ev.contains(Event::HumanBlocked) {
            total += r.human_blocked;
        }
        if ev.contains(Event::Bump) {
            total += r.bump;
        }
        if ev.contains(Event::Collision) {
            total += r.collision;
        }
        if ev.contains(Event::TookIntended) {
            total += r.took_intended;
        }
        if ev.contains(Event::DeliveredByHuman) {
            total += r.deliver;
        }
        if ev.contains(Event::DeliveredByRobot) {
            total += r.deliver;
        }
        if ev.contains(Event::Completed) {
            total += r.complete;
        }
        total
    }

    /// The intentions consistent with x, as a bit per label: the held object while the
    /// human holds one; otherwise each floor object and `none`. A terminal x has only `none`.
    pub fn consistent_intentions(&self, x: Observed) -> u32 {
        let k = self.objects();
        match x.human_load(k) {
            Some(i) => 1 << i,
            None => x.floor_mask(k) | 1 << k,
        }
    }

    /// The model's distribution of the human's action in x with intention g, in action
    /// order: Boltzmann towards g (the box while holding), uniform for `none`.
    #[inline]
    pub fn human_action_probs(&self, x: Observed, g: Intention) -> [f64; 5] {
        self.primary().action_probs(self, x, g)
    }

    /// The redraw distribution at the human's cell of x: each floor object g with weight
    /// exp(-redraw_beta · d_g(c)) and `none` with weight `idle`; only `none` if no object is
    /// on the floor.
    pub fn redraw(&self, x: Observed) -> IntentionDist {
        let mut p = [0.0; MAX_LABELS];
        self.redraw_into(x, &mut p);
        p
    }

    /// [`Domain::redraw`] into a caller's buffer: writes the labels `0..=k` and leaves the
    /// labels past `k` as they are (zero in a zeroed buffer). The hot loops of the builders
    /// and of the generative model use it, since returning 17 floats by value costs a copy.
    #[inline]
    pub fn redraw_into(&self, x: Observed, p: &mut IntentionDist) {
        self.primary().redraw_into(self, x, p)
    }

    /// The intention after a step with intention g that reached x', by the first rule that
    /// matches: the object the human just picked up; the object it holds; a redraw if g is
    /// an object no longer on the floor; otherwise g, or with probability `switch` a redraw.
    ///
    /// Only the intention g and the x' reached matter: rules 1 and 2 both give the object
    /// the human holds in x'.
    pub fn next_intention(&self, g: Intention, next: Observed) -> IntentionDist {
        let mut p = [0.0; MAX_LABELS];
        self.next_intention_into(g, next, &mut p);
        p
    }

    /// [`Domain::next_intention`] into a caller's buffer, writing the labels `0..=k` only
    /// (as [`Domain::redraw_into`]).
    #[inline]
    pub fn next_intention_into(&self, g: Intention, next: Observed, p: &mut IntentionDist) {
        self.primary().next_intention_into(self, g, next, p)
    }

    /// The Boltzmann model of `[human_model]`, with the tables built for it.
    #[inline]
    pub(crate) fn primary(&self) -> Boltzmann<'_> {
        let m = &self.scenario.human_model;
        Boltzmann {
            move_probs: &self.move_probs,
            redraw_weight: &self.redraw_weight,
            idle: m.idle,
            switch: m.switch,
        }
    }

    /// The initial distribution of the intention: the redraw at the human's start.
    pub fn initial_intention(&self) -> IntentionDist {
        self.redraw(self.initial())
    }
}

/// A Boltzmann model of the human with its tables: `[human_model]`'s
/// ([`Domain::primary`]) or a `boltzmann` type's. Every Boltzmann computation of the crate
/// goes through these functions, so that one type computes exactly what one model did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Boltzmann<'a> {
    /// `move_probs[g * cells + c]`, as [`move_table`] builds it.
    pub(crate) move_probs: &'a [[f64; 5]],
    /// `redraw_weight[g * cells + c]`, as [`redraw_table`] builds it.
    pub(crate) redraw_weight: &'a [f64],
    /// The redraw weight of `none`.
    pub(crate) idle: f64,
    /// The probability per step of redrawing an intention still possible.
    pub(crate) switch: f64,
}

impl Boltzmann<'_> {
    /// [`Domain::human_action_probs`] for this model.
    #[inline]
    pub(crate) fn action_probs(&self, d: &Domain, x: Observed, g: Intention) -> [f64; 5] {
        let k = d.objects();
        match g {
            Intention::None => [0.2; 5],
            Intention::Object(i) => {
                let goal = if x.status(i as usize) == Status::Human {
                    k
                } else {
                    i as usize
                };
                self.move_probs[goal * d.cells + x.human() as usize]
            }
        }
    }

    /// The unnormalised redraw weight exp(-redraw_beta · d_g(c)) of object g at cell c.
    #[inline]
    pub(crate) fn redraw_weight(&self, d: &Domain, g: usize, c: u16) -> f64 {
        self.redraw_weight[g * d.cells + c as usize]
    }

    /// [`Domain::redraw_into`] for this model.
    #[inline]
    pub(crate) fn redraw_into(&self, d: &Domain, x: Observed, p: &mut IntentionDist) {
        let k = d.objects();
        let p = &mut p[..=k];
        p.fill(0.0);
        let c = x.human() as usize;
        let mut total = 0.0;
        // Set bits in increasing order: the same sum, in the same order, as a loop over g.
        let mut floor = x.floor_mask(k);
        while floor != 0 {
            let g = floor.trailing_zeros() as usize;
            floor &= floor - 1;
            p[g] = self.redraw_weight[g * d.cells + c];
            total += p[g];
        }
        if total == 0.0 {
            p[k] = 1.0;
            return;
        }
        p[k] = self.idle;
        total += p[k];
        for q in p {
            *q /= total;
        }
    }

    /// [`Domain::next_intention_into`] for this model.
    #[inline]
    pub(crate) fn next_intention_into(
        &self,
        d: &Domain,
        g: Intention,
        next: Observed,
        p: &mut IntentionDist,
    ) {
        let k = d.objects();
        if let Some(i) = next.human_load(k) {
            p[..=k].fill(0.0);
            p[i] = 1.0;
            return;
        }
        match g {
            Intention::Object(i) if next.status(i as usize) != Status::Floor => {
                self.redraw_into(d, next, p)
            }
            _ => {
                let switch = self.switch;
                if switch > 0.0 {
                    self.redraw_into(d, next, p);
                    for q in &mut p[..=k] {
                        *q *= switch;
                    }
                } else {
                    p[..=k].fill(0.0);
                }
                p[g.label(k)] += 1.0 - switch;
            }
        }
    }
}

/// `move_probs[g * cells + c]`: the Boltzmann action probabilities with rationality `beta`
/// of a human on c heading to goal g (the objects, then the box).
fn move_table(
    beta: f64,
    k: usize,
    cells: usize,
    wall: &[bool],
    neighbor: &[u16],
    dist: &[u32],
) -> Vec<[f64; 5]> {
    let mut move_probs = vec![[0.0; 5]; (k + 1) * cells];
    for g in 0..=k {
        for c in 0..cells {
            if wall[c] || dist[g * cells + c] == u32::MAX {
                continue;
            }
            let d = |a: usize| dist[g * cells + neighbor[c * 5 + a] as usize] as f64;
            // Relative to the smallest distance, so that large β never underflows to an
            // all-zero row.
            let best = (0..5).map(d).fold(f64::INFINITY, f64::min);
            let weights: [f64; 5] = std::array::from_fn(|a| (-beta * (d(a) - best)).exp());
            let total: f64 = weights.iter().sum();
            move_probs[g * cells + c] = weights.map(|wt| wt / total);
        }
    }
    move_probs
}

/// `redraw_weight[g * cells + c] = exp(-redraw_beta · d_g(c))` for the objects g.
fn redraw_table(redraw_beta: f64, k: usize, cells: usize, dist: &[u32]) -> Vec<f64> {
    let mut redraw_weight = vec![0.0; k * cells];
    for g in 0..k {
        for c in 0..cells {
            let d = dist[g * cells + c];
            if d != u32::MAX {
                redraw_weight[g * cells + c] = (-redraw_beta * d as f64).exp();
            }
        }
    }
    redraw_weight
}

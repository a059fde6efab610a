//! The state encoding: actions, the observed part x as a compact value, the hidden
//! intention y, and the events a step can raise.

use std::fmt;

use serde::{Deserialize, Serialize};

/// An action of the robot or the human, in the design's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Action {
    /// y - 1.
    North = 0,
    /// y + 1.
    South = 1,
    /// x + 1.
    East = 2,
    /// x - 1.
    West = 3,
    /// Stay.
    Wait = 4,
}

impl Action {
    /// Every action, in order: North, South, East, West, Wait.
    pub const ALL: [Action; 5] = [
        Action::North,
        Action::South,
        Action::East,
        Action::West,
        Action::Wait,
    ];

    /// The action with index `i` (0..5).
    pub fn from_index(i: usize) -> Action {
        Action::ALL[i]
    }

    /// The index of the action in the order.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Action::North => "north",
            Action::South => "south",
            Action::East => "east",
            Action::West => "west",
            Action::Wait => "wait",
        }
    }

    /// The action of a lower-case [`Action::name`].
    pub fn from_name(name: &str) -> Option<Action> {
        Action::ALL.into_iter().find(|a| a.name() == name)
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where an object is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// On the floor at its place.
    Floor = 0,
    /// Carried by the robot.
    Robot = 1,
    /// Carried by the human.
    Human = 2,
    /// In the box.
    Boxed = 3,
}

/// The observed part x: both agents' cells and every object's status (the loads follow from
/// the statuses). Packed in 64 bits: robot cell (16 bits), human cell (16 bits), then two
/// bits per object, so that 16 objects ([`crate::MAX_OBJECTS`]) fill the word exactly and a
/// cell index must fit in 16 bits (hence [`crate::MAX_SIDE`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Observed(u64);

impl Observed {
    /// Both agents at their cells, every object with the given status (at most
    /// [`crate::MAX_OBJECTS`] of them are kept; objects past the list are on the floor).
    pub fn new(robot: u16, human: u16, statuses: &[Status]) -> Observed {
        let mut bits = 0u64;
        for (i, &s) in statuses.iter().take(crate::limits::MAX_OBJECTS).enumerate() {
            bits |= (s as u64) << (2 * i);
        }
        Observed(robot as u64 | (human as u64) << 16 | bits << 32)
    }

    /// The robot's cell index.
    #[inline]
    pub fn robot(self) -> u16 {
        self.0 as u16
    }

    /// The human's cell index.
    #[inline]
    pub fn human(self) -> u16 {
        (self.0 >> 16) as u16
    }

    /// The status of object `i`.
    #[inline]
    pub fn status(self, i: usize) -> Status {
        match (self.0 >> (32 + 2 * i)) & 3 {
            0 => Status::Floor,
            1 => Status::Robot,
            2 => Status::Human,
            _ => Status::Boxed,
        }
    }

    /// The same x with object `i` in status `s`.
    #[inline]
    pub fn with_status(self, i: usize, s: Status) -> Observed {
        let shift = 32 + 2 * i;
        Observed((self.0 & !(3 << shift)) | (s as u64) << shift)
    }

    /// The same x with the robot on `cell`.
    #[inline]
    pub fn with_robot(self, cell: u16) -> Observed {
        Observed((self.0 & !0xffff) | cell as u64)
    }

    /// The same x with the human on `cell`.
    #[inline]
    pub fn with_human(self, cell: u16) -> Observed {
        Observed((self.0 & !(0xffff << 16)) | (cell as u64) << 16)
    }

    /// The status bits of the first `objects` objects (two per object, in 32 bits).
    #[inline]
    fn status_bits(self, objects: usize) -> u32 {
        (self.0 >> 32) as u32 & low_bits(2 * objects)
    }

    /// A bit per object (at bit 2i, as in the packing) whose status is `s`.
    #[inline]
    fn even_bits_with(self, objects: usize, s: Status) -> u32 {
        let bits = self.status_bits(objects);
        let (lo, hi) = (bits & EVEN_BITS, (bits >> 1) & EVEN_BITS);
        match s {
            Status::Floor => !(lo | hi) & EVEN_BITS & low_bits(2 * objects),
            Status::Robot => lo & !hi,
            Status::Human => hi & !lo,
            Status::Boxed => lo & hi,
        }
    }

    /// The object the robot carries.
    #[inline]
    pub fn robot_load(self, objects: usize) -> Option<usize> {
        let m = self.even_bits_with(objects, Status::Robot);
        (m != 0).then(|| m.trailing_zeros() as usize / 2)
    }

    /// The object the human carries.
    #[inline]
    pub fn human_load(self, objects: usize) -> Option<usize> {
        let m = self.even_bits_with(objects, Status::Human);
        (m != 0).then(|| m.trailing_zeros() as usize / 2)
    }

    /// A bit per object on the floor (bit i for object i).
    #[inline]
    pub fn floor_mask(self, objects: usize) -> u32 {
        compress_even_bits(self.even_bits_with(objects, Status::Floor))
    }

    /// A bit per object with status `s` (bit i for object i).
    #[inline]
    pub fn mask_of(self, objects: usize, s: Status) -> u32 {
        compress_even_bits(self.even_bits_with(objects, s))
    }

    /// Whether every object is boxed.
    #[inline]
    pub fn all_boxed(self, objects: usize) -> bool {
        self.status_bits(objects) == low_bits(2 * objects)
    }

    /// The packed value: a stable key for hashing and ordering.
    #[inline]
    pub fn key(self) -> u64 {
        self.0
    }

    /// The observed part with this packed value ([`Observed::key`]); any value is a
    /// well-formed x, whether the model can reach it or not (`Generative::check` tells).
    #[inline]
    pub const fn from_key(key: u64) -> Observed {
        Observed(key)
    }
}

/// Bit 2i of every object i: the low status bits.
const EVEN_BITS: u32 = 0x5555_5555;

/// The lowest `n` bits set (all 32 from n = 32 on).
#[inline]
fn low_bits(n: usize) -> u32 {
    if n >= 32 { u32::MAX } else { (1u32 << n) - 1 }
}

/// Gathers bits 0, 2, 4, ... of `x` (the others zero) into bits 0, 1, 2, ...
#[inline]
fn compress_even_bits(x: u32) -> u32 {
    let mut x = x & EVEN_BITS;
    x = (x | x >> 1) & 0x3333_3333;
    x = (x | x >> 2) & 0x0f0f_0f0f;
    x = (x | x >> 4) & 0x00ff_00ff;
    (x | x >> 8) & 0x0000_ffff
}

impl fmt::Debug for Observed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Observed(robot {}, human {}, [",
            self.robot(),
            self.human()
        )?;
        for i in 0..crate::limits::MAX_OBJECTS {
            write!(f, "{}", ["f", "r", "h", "b"][self.status(i) as usize])?;
        }
        write!(f, "])")
    }
}

/// The human's intention y: an object, or no particular intention.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Intention {
    /// Object i (on the floor, or carried to the box).
    Object(u8),
    /// No particular intention.
    None,
}

impl Intention {
    /// The label: object i is i, `none` is the number of objects. Labels order the hidden
    /// values of every x.
    #[inline]
    pub fn label(self, objects: usize) -> usize {
        match self {
            Intention::Object(i) => i as usize,
            Intention::None => objects,
        }
    }

    /// The intention with this label.
    #[inline]
    pub fn from_label(label: usize, objects: usize) -> Intention {
        if label >= objects {
            Intention::None
        } else {
            Intention::Object(label as u8)
        }
    }

    /// A short name: `o0`, `o1`, ..., or `none`.
    pub fn name(self) -> String {
        match self {
            Intention::Object(i) => format!("o{i}"),
            Intention::None => "none".to_string(),
        }
    }
}

/// The events of one step, as a set.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Events(u8);

/// One kind of event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Event {
    /// The human tried to move into the robot's cell and stayed.
    HumanBlocked = 0,
    /// The robot moved off the grid or into a wall and stayed.
    Bump = 1,
    /// The robot tried to move into the human's (new) cell and stayed.
    Collision = 2,
    /// The robot picked up the object the human intended.
    TookIntended = 3,
    /// The human put an object in the box.
    DeliveredByHuman = 4,
    /// The robot put an object in the box.
    DeliveredByRobot = 5,
    /// Every object is now in the box.
    Completed = 6,
}

impl Event {
    /// Every kind, in order.
    pub const ALL: [Event; 7] = [
        Event::HumanBlocked,
        Event::Bump,
        Event::Collision,
        Event::TookIntended,
        Event::DeliveredByHuman,
        Event::DeliveredByRobot,
        Event::Completed,
    ];

    /// The design's name of the event.
    pub fn name(self) -> &'static str {
        match self {
            Event::HumanBlocked => "HumanBlocked",
            Event::Bump => "Bump",
            Event::Collision => "Collision",
            Event::TookIntended => "TookIntended",
            Event::DeliveredByHuman => "Delivered(Human)",
            Event::DeliveredByRobot => "Delivered(Robot)",
            Event::Completed => "Completed",
        }
    }
}

impl Events {
    /// No event.
    pub const NONE: Events = Events(0);

    /// Adds an event.
    #[inline]
    pub fn insert(&mut self, e: Event) {
        self.0 |= 1 << e as u8;
    }

    /// The set without `e`.
    #[inline]
    pub fn without(self, e: Event) -> Events {
        Events(self.0 & !(1 << e as u8))
    }

    /// Whether `e` happened.
    #[inline]
    pub fn contains(self, e: Event) -> bool {
        self.0 & (1 << e as u8) != 0
    }

    /// Whether nothing happened.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The events, in order.
    pub fn iter(self) -> impl Iterator<Item = Event> {
        Event::ALL.into_iter().filter(move |&e| self.contains(e))
    }

    /// The raw bits (one per [`Event`], in order): a dense index for tables.
    #[inline]
    pub fn bits(self) -> u8 {
        self.0
    }
}

impl fmt::Debug for Events {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.iter().map(Event::name)).finish()
    }
}

impl FromIterator<Event> for Events {
    fn from_iter<I: IntoIterator<Item = Event>>(iter: I) -> Self {
        let mut e = Events::NONE;
        for x in iter {
            e.insert(x);
        }
        e
    }
}

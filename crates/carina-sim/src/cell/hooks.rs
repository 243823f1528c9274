//! Contact filtering between links of the same robot that touch by construction.
//!
//! As in an SRDF "adjacent links" list: links rigidly joined through fixed joints form one
//! rigid cluster; two links are *adjacent* when their clusters are at most
//! [`SELF_CONTACT_JOINT_DISTANCE`] moving joints apart. Their primitive colliders overlap at the joints, so contacts
//! between them are not collisions. All other self-contacts are kept (and become faults).

use rapier3d::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use urdf_rs::{JointType, Robot};

/// Links whose rigid clusters are at most this many moving joints apart are not checked
/// against each other: the primitive housings of a UR overlap across the shoulder
/// (base ↔ upper arm) and the wrist (forearm ↔ wrist 2) at every configuration.
pub const SELF_CONTACT_JOINT_DISTANCE: usize = 2;

/// Pairs of link names (sorted) of `robot` that are adjacent.
pub fn adjacent_links(robot: &Robot) -> BTreeSet<(String, String)> {
    // Union-find over fixed joints.
    let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let index: BTreeMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let mut parent: Vec<usize> = (0..names.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let ends = |j: &urdf_rs::Joint| {
        Some((
            *index.get(j.parent.link.as_str())?,
            *index.get(j.child.link.as_str())?,
        ))
    };
    for j in &robot.joints {
        if j.joint_type == JointType::Fixed
            && let Some((a, b)) = ends(j)
        {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[ra] = rb;
        }
    }
    let cluster: Vec<usize> = (0..names.len()).map(|i| find(&mut parent, i)).collect();
    // Cluster graph: one edge per moving joint.
    let mut edges: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
    for j in &robot.joints {
        if j.joint_type != JointType::Fixed
            && let Some((a, b)) = ends(j)
        {
            let (ca, cb) = (cluster[a], cluster[b]);
            edges.entry(ca).or_default().insert(cb);
            edges.entry(cb).or_default().insert(ca);
        }
    }
    // Clusters within SELF_CONTACT_JOINT_DISTANCE moving joints of each other.
    let mut near = BTreeSet::new();
    for &c in cluster.iter() {
        let mut frontier = BTreeSet::from([c]);
        let mut seen = frontier.clone();
        for _ in 0..SELF_CONTACT_JOINT_DISTANCE {
            let mut next = BTreeSet::new();
            for f in &frontier {
                for n in edges.get(f).into_iter().flatten() {
                    if seen.insert(*n) {
                        next.insert(*n);
                    }
                }
            }
            frontier = next;
        }
        for s in seen {
            near.insert((c.min(s), c.max(s)));
        }
    }
    let mut out = BTreeSet::new();
    for a in 0..names.len() {
        for b in (a + 1)..names.len() {
            let (ca, cb) = (cluster[a], cluster[b]);
            if near.contains(&(ca.min(cb), ca.max(cb))) {
                let (x, y) = (names[a].to_string(), names[b].to_string());
                out.insert(if x < y { (x, y) } else { (y, x) });
            }
        }
    }
    out
}

/// A physics hook that drops contacts between the given collider pairs.
#[derive(Debug, Default, Clone)]
pub struct PairFilter {
    excluded: BTreeSet<(u32, u32)>,
}

fn key(a: ColliderHandle, b: ColliderHandle) -> (u32, u32) {
    let (x, y) = (a.into_raw_parts().0, b.into_raw_parts().0);
    (x.min(y), x.max(y))
}

impl PairFilter {
    /// Excludes the pair `(a, b)`.
    pub fn exclude(&mut self, a: ColliderHandle, b: ColliderHandle) {
        self.excluded.insert(key(a, b));
    }

    /// Number of excluded pairs.
    pub fn len(&self) -> usize {
        self.excluded.len()
    }

    /// True when nothing is excluded.
    pub fn is_empty(&self) -> bool {
        self.excluded.is_empty()
    }
}

impl PhysicsHooks for PairFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        if self
            .excluded
            .contains(&key(context.collider1, context.collider2))
        {
            None
        } else {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_clusters_and_single_moving_joints_are_adjacent() {
        let xml = r#"<robot name="r">
          <link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="e"/>
          <joint name="ab" type="revolute"><parent link="a"/><child link="b"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
          <joint name="cd" type="revolute"><parent link="c"/><child link="d"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="de" type="revolute"><parent link="d"/><child link="e"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"#;
        let robot = urdf_rs::read_from_string(xml).unwrap();
        let adj = adjacent_links(&robot);
        let has = |x: &str, y: &str| adj.contains(&(x.to_string(), y.to_string()));
        assert!(has("a", "b") && has("a", "c") && has("b", "c") && has("c", "d"));
        assert!(has("b", "d") && has("d", "e") && has("a", "d") && has("c", "e"));
        assert!(has("b", "e") && !has("a", "e"));
    }
}

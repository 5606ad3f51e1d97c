//! Who may attach: the credential rule, the same as the socket's file mode states. The
//! host's own user always; with `--group G`, also any user whose primary or supplementary
//! group is `G`. The host applies it to each peer's credentials (`SO_PEERCRED`), so a loose
//! file mode alone lets nobody in.

use std::io;
use std::os::fd::AsFd;

/// The rule: the owner's uid and, with `--group`, one group id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Access {
    pub owner: u32,
    pub group: Option<u32>,
}

/// A connected peer's credentials.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Peer {
    pub uid: u32,
    pub gid: u32,
    /// Supplementary groups (from `/proc/PID/status`; empty where unknown).
    pub groups: Vec<u32>,
    pub pid: Option<u32>,
}

impl Access {
    /// The host's user only.
    pub fn owner_only() -> Self {
        Access {
            owner: rustix::process::geteuid().as_raw(),
            group: None,
        }
    }

    /// Whether `peer` may attach.
    pub fn admits(&self, peer: &Peer) -> bool {
        peer.uid == self.owner
            || self
                .group
                .is_some_and(|g| peer.gid == g || peer.groups.contains(&g))
    }

    /// The socket directory's mode: 0700, or 0770 with a group.
    pub fn dir_mode(&self) -> u32 {
        if self.group.is_some() {
            0o770
        } else {
            0o700
        }
    }

    /// The socket's mode: 0600, or 0660 with a group.
    pub fn socket_mode(&self) -> u32 {
        if self.group.is_some() {
            0o660
        } else {
            0o600
        }
    }
}

/// The id of group `name` in `/etc/group`-format text (`name:x:gid:members`).
pub fn group_id(etc_group: &str, name: &str) -> Option<u32> {
    etc_group.lines().find_map(|line| {
        let mut fields = line.split(':');
        (fields.next() == Some(name))
            .then(|| fields.nth(1).and_then(|g| g.trim().parse().ok()))
            .flatten()
    })
}

/// The name of group `gid` in `/etc/group`-format text.
pub fn group_name(etc_group: &str, gid: u32) -> Option<String> {
    etc_group.lines().find_map(|line| {
        let mut fields = line.split(':');
        let name = fields.next()?;
        (fields.nth(1)?.trim().parse::<u32>().ok()? == gid).then(|| name.to_string())
    })
}

/// A `--group` that names no group of this machine.
#[derive(Debug, thiserror::Error)]
pub enum GroupError {
    #[error("--group {name}: cannot read /etc/group: {source}")]
    Unreadable { name: String, source: io::Error },
    #[error("--group {0}: no such group")]
    NoSuchGroup(String),
}

/// Looks up group `name` on this machine.
pub fn lookup_group(name: &str) -> Result<u32, GroupError> {
    if let Ok(gid) = name.parse::<u32>() {
        return Ok(gid);
    }
    let text = std::fs::read_to_string("/etc/group").map_err(|source| GroupError::Unreadable {
        name: name.to_string(),
        source,
    })?;
    group_id(&text, name).ok_or_else(|| GroupError::NoSuchGroup(name.to_string()))
}

/// The supplementary groups in `/proc/PID/status` text (its `Groups:` line).
pub fn status_groups(status: &str) -> Vec<u32> {
    status
        .lines()
        .find_map(|l| l.strip_prefix("Groups:"))
        .map(|g| {
            g.split_whitespace()
                .filter_map(|n| n.parse().ok())
                .collect()
        })
        .unwrap_or_default()
}

/// The credentials of the process at the other end of a Unix socket.
pub fn peer_of(stream: impl AsFd) -> io::Result<Peer> {
    let cred = rustix::net::sockopt::socket_peercred(stream)?;
    let pid = u32::try_from(cred.pid.as_raw_nonzero().get()).ok();
    let groups = pid
        .and_then(|p| std::fs::read_to_string(format!("/proc/{p}/status")).ok())
        .map(|s| status_groups(&s))
        .unwrap_or_default();
    Ok(Peer {
        uid: cred.uid.as_raw(),
        gid: cred.gid.as_raw(),
        groups,
        pid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peer(uid: u32, gid: u32, groups: &[u32]) -> Peer {
        Peer {
            uid,
            gid,
            groups: groups.to_vec(),
            pid: None,
        }
    }

    #[test]
    fn only_the_owner_gets_in_without_a_group() {
        let a = Access {
            owner: 1000,
            group: None,
        };
        assert!(a.admits(&peer(1000, 1000, &[])));
        assert!(!a.admits(&peer(1001, 1000, &[1000])));
        assert!(!a.admits(&peer(0, 0, &[])));
        assert_eq!((a.dir_mode(), a.socket_mode()), (0o700, 0o600));
    }

    #[test]
    fn with_a_group_its_members_get_in_and_nobody_else() {
        let a = Access {
            owner: 1000,
            group: Some(2000),
        };
        assert!(a.admits(&peer(1000, 1000, &[])));
        assert!(a.admits(&peer(1001, 2000, &[])), "primary group");
        assert!(
            a.admits(&peer(1002, 1002, &[27, 2000])),
            "supplementary group"
        );
        assert!(
            !a.admits(&peer(1003, 1003, &[27])),
            "another uid, not in the group"
        );
        assert_eq!((a.dir_mode(), a.socket_mode()), (0o770, 0o660));
    }

    #[test]
    fn groups_are_read_from_etc_group_and_proc_status() {
        let etc = "root:x:0:\nlab:x:2000:ana,ben\nlabmates:x:2001:\n";
        assert_eq!(group_id(etc, "lab"), Some(2000));
        assert_eq!(group_id(etc, "labmates"), Some(2001));
        assert_eq!(group_id(etc, "la"), None);
        assert_eq!(group_name(etc, 2001).as_deref(), Some("labmates"));
        assert_eq!(group_name(etc, 7), None);
        let status = "Name:\tbash\nUid:\t1000\t1000\t1000\t1000\nGroups:\t4 27 2000 \n";
        assert_eq!(status_groups(status), vec![4, 27, 2000]);
        assert!(status_groups("Name: x\n").is_empty());
    }
}

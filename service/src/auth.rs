//! Bearer-token authentication and role checks.
//!
//! Why it exists: every call of service/docs/INTERFACE.md names the role it needs. A token has one role:
//! `reader`, `planner`, `approver`, `agent` or `admin`; every role includes `reader`, and `admin`
//! includes all. Tokens are configured as SHA-256 digests (the service never stores a token), or
//! for development as plain `REDRES_TOKENS="role:token,..."`, which are hashed on load.

use std::collections::HashMap;

use redres_api::canon::sha256_hex;
use serde::Deserialize;

/// Why a caller may not do this.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AuthError {
    /// No token, a malformed `Authorization` header, or an unknown token (401).
    #[error("{0}")]
    Unauthorized(String),
    /// The token's role does not allow this (403).
    #[error("{0}")]
    Forbidden(String),
}

/// A token's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Read jobs and plans.
    Reader,
    /// Submit, cancel, evaluate.
    Planner,
    /// Approve plans.
    Approver,
    /// Lease approved jobs, post executions.
    Agent,
    /// Everything.
    Admin,
}

impl Role {
    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Reader => "reader",
            Role::Planner => "planner",
            Role::Approver => "approver",
            Role::Agent => "agent",
            Role::Admin => "admin",
        }
    }

    /// Whether a token with this role may do what `required` may.
    pub fn allows(self, required: Role) -> bool {
        self == Role::Admin || self == required || required == Role::Reader
    }
}

impl From<Role> for redres_api::TokenRole {
    fn from(r: Role) -> Self {
        use redres_api::TokenRole as T;
        match r {
            Role::Reader => T::Reader,
            Role::Planner => T::Planner,
            Role::Approver => T::Approver,
            Role::Agent => T::Agent,
            Role::Admin => T::Admin,
        }
    }
}

impl Role {
    /// Every role a token with this role may act as, its own first (`admin`: all five).
    pub fn acts_as(self) -> Vec<Role> {
        let mut v = vec![self];
        v.extend(
            [Role::Approver, Role::Planner, Role::Agent, Role::Reader]
                .into_iter()
                .filter(|&r| r != self && self.allows(r)),
        );
        v
    }
}

impl std::str::FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "reader" => Role::Reader,
            "planner" => Role::Planner,
            "approver" => Role::Approver,
            "agent" => Role::Agent,
            "admin" => Role::Admin,
            _ => {
                return Err(format!(
                    "unknown role {s:?}; expected reader, planner, approver, agent or admin"
                ))
            }
        })
    }
}

/// One configured token.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TokenConfig {
    /// Who holds it (recorded in approvals and executions).
    pub name: String,
    /// Its role.
    pub role: Role,
    /// Lower-case hex SHA-256 of the token.
    pub sha256: String,
}

impl TokenConfig {
    /// A token given in plain text (development): named `role-<first 8 hex of its digest>`.
    pub fn plain(role: Role, token: &str) -> TokenConfig {
        let sha256 = sha256_hex(token.as_bytes());
        TokenConfig {
            name: format!("{}-{}", role.as_str(), &sha256[..8]),
            role,
            sha256,
        }
    }
}

/// The caller, once authenticated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller {
    /// Token name.
    pub name: String,
    /// Token role.
    pub role: Role,
}

impl Caller {
    /// `Ok` when the caller's role allows `required`, else 403.
    pub fn require(&self, required: Role) -> Result<(), AuthError> {
        if self.role.allows(required) {
            Ok(())
        } else {
            Err(AuthError::Forbidden(format!(
                "this call needs the {} role; the token has {}",
                required.as_str(),
                self.role.as_str()
            )))
        }
    }
}

/// Digest → holder. Replaceable as a whole while the service runs ([`Tokens::replace`]: SIGHUP
/// re-reads the configured tokens), so a token added to the configuration works without a
/// restart.
#[derive(Debug, Default)]
pub struct Tokens {
    by_digest: std::sync::RwLock<HashMap<String, Caller>>,
}

fn index(tokens: &[TokenConfig]) -> HashMap<String, Caller> {
    tokens
        .iter()
        .map(|t| {
            (
                t.sha256.to_ascii_lowercase(),
                Caller {
                    name: t.name.clone(),
                    role: t.role,
                },
            )
        })
        .collect()
}

impl Tokens {
    /// Index the configured tokens.
    pub fn new(tokens: &[TokenConfig]) -> Tokens {
        Tokens {
            by_digest: std::sync::RwLock::new(index(tokens)),
        }
    }

    /// Replace every token by `tokens` at once (a request sees the old set or the new one);
    /// returns how many there are now.
    pub fn replace(&self, tokens: &[TokenConfig]) -> usize {
        let new = index(tokens);
        let n = new.len();
        *self.by_digest.write().unwrap_or_else(|e| e.into_inner()) = new;
        n
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, HashMap<String, Caller>> {
        self.by_digest.read().unwrap_or_else(|e| e.into_inner())
    }

    /// Number of tokens.
    pub fn len(&self) -> usize {
        self.read().len()
    }

    /// Whether none are configured.
    pub fn is_empty(&self) -> bool {
        self.read().is_empty()
    }

    /// Authenticate an `Authorization` header value.
    pub fn authenticate(&self, header: Option<&str>) -> Result<Caller, AuthError> {
        let Some(h) = header else {
            return Err(AuthError::Unauthorized(
                "missing Authorization: Bearer token".into(),
            ));
        };
        let token = h
            .strip_prefix("Bearer ")
            .or_else(|| h.strip_prefix("bearer "))
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .ok_or_else(|| {
                AuthError::Unauthorized("the Authorization header must be `Bearer TOKEN`".into())
            })?;
        self.read()
            .get(&sha256_hex(token.as_bytes()))
            .cloned()
            .ok_or_else(|| AuthError::Unauthorized("unknown token".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_include_reader_and_admin_includes_all() {
        for r in [
            Role::Reader,
            Role::Planner,
            Role::Approver,
            Role::Agent,
            Role::Admin,
        ] {
            assert!(r.allows(Role::Reader));
            assert!(Role::Admin.allows(r));
        }
        assert!(!Role::Planner.allows(Role::Approver));
        assert!(!Role::Reader.allows(Role::Planner));
        assert!(!Role::Agent.allows(Role::Planner));
    }

    #[test]
    fn acts_as_lists_exactly_the_allowed_roles() {
        let all = [
            Role::Reader,
            Role::Planner,
            Role::Approver,
            Role::Agent,
            Role::Admin,
        ];
        for r in all {
            let v = r.acts_as();
            assert_eq!(v[0], r);
            for q in all {
                assert_eq!(v.contains(&q), r.allows(q), "{r:?} as {q:?}");
            }
        }
        assert_eq!(Role::Approver.acts_as(), vec![Role::Approver, Role::Reader]);
        assert_eq!(Role::Reader.acts_as(), vec![Role::Reader]);
    }

    #[test]
    fn tokens_authenticate_by_digest() {
        let t = Tokens::new(&[TokenConfig::plain(Role::Planner, "s3cret")]);
        assert_eq!(
            t.authenticate(Some("Bearer s3cret")).unwrap().role,
            Role::Planner
        );
        assert!(t.authenticate(Some("Bearer nope")).is_err());
        assert!(t.authenticate(Some("Basic s3cret")).is_err());
        assert!(t.authenticate(None).is_err());
    }
}

//! Editing a scenario's TOML tree by key path (campaign settings, `--set`-style overrides).

/// Set `path` (`a.b[1].c` or `a.b.1.c`) in a TOML tree.
pub fn set_path(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (name, rest) = part.split_once('[').unwrap_or((part, ""));
        if !name.is_empty() {
            segments.push(name.to_string());
        }
        for idx in rest.split('[') {
            let idx = idx.trim_end_matches(']');
            if !idx.is_empty() {
                segments.push(idx.to_string());
            }
        }
    }
    let Some((last, parents)) = segments.split_last() else {
        return Err("empty path".into());
    };
    let mut node = root;
    for seg in parents {
        node = match node {
            toml::Value::Table(t) => t
                .entry(seg.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            toml::Value::Array(a) => {
                let i: usize = seg
                    .parse()
                    .map_err(|_| format!("`{seg}` is not a list index"))?;
                let n = a.len();
                a.get_mut(i)
                    .ok_or_else(|| format!("index {i} out of range (the list has {n})"))?
            }
            _ => return Err(format!("`{seg}`: not a table or a list")),
        };
    }
    match node {
        toml::Value::Table(t) => {
            t.insert(last.clone(), value);
        }
        toml::Value::Array(a) => {
            let i: usize = last
                .parse()
                .map_err(|_| format!("`{last}` is not a list index"))?;
            let n = a.len();
            *a.get_mut(i)
                .ok_or_else(|| format!("index {i} out of range (the list has {n})"))? = value;
        }
        _ => return Err(format!("`{last}`: parent is not a table or a list")),
    }
    Ok(())
}

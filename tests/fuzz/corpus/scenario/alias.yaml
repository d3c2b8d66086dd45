model: {name: vanderpol}
roa: &a {level_set: {starts: 2}}
montecarlo: *a

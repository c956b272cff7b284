name: x
? [a]
: 1
steps: []

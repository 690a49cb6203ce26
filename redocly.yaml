extends:
  - recommended
rules:
  # Operations that cannot fail on input (GET of a list) document 503 instead of a 4xx.
  operation-4xx-response: off

# Spectral lint of the API contract (beside Redocly's): `make lint`.
extends: ["spectral:oas"]
rules:
  operation-operationId: error
  operation-tags: error
  operation-description: error
  info-contact: error
  # Every operation documents how it can fail for the client.
  asr-4xx-documented:
    description: every operation documents at least one 4xx response
    severity: error
    given: "$.paths[*][get,put,post,patch,delete].responses"
    then:
      function: schema
      functionOptions:
        schema:
          type: object
          not:
            propertyNames:
              not:
                pattern: "^4"
  # Every request body shows an example, every operation says what it does.
  asr-request-example:
    description: every JSON request body has an example
    severity: error
    given: "$.paths[*][put,post,patch].requestBody.content[application/json]"
    then:
      field: example
      function: truthy

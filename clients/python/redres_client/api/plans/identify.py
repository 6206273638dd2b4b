from http import HTTPStatus
from typing import Any

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.identification import Identification
from ...models.identify_request import IdentifyRequest
from ...models.problem import Problem
from ...types import Response


def _get_kwargs(
    *,
    body: IdentifyRequest,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}

    _kwargs: dict[str, Any] = {
        "method": "post",
        "url": "/v1/identify",
    }

    _kwargs["json"] = body.to_dict()

    headers["Content-Type"] = "application/json"

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Identification | Problem | None:
    if response.status_code == 200:
        response_200 = Identification.from_dict(response.json())

        return response_200

    if response.status_code == 400:
        response_400 = Problem.from_dict(response.json())

        return response_400

    if response.status_code == 401:
        response_401 = Problem.from_dict(response.json())

        return response_401

    if response.status_code == 403:
        response_403 = Problem.from_dict(response.json())

        return response_403

    if response.status_code == 413:
        response_413 = Problem.from_dict(response.json())

        return response_413

    if response.status_code == 415:
        response_415 = Problem.from_dict(response.json())

        return response_415

    if response.status_code == 422:
        response_422 = Problem.from_dict(response.json())

        return response_422

    if response.status_code == 429:
        response_429 = Problem.from_dict(response.json())

        return response_429

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Response[Identification | Problem]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    *,
    client: AuthenticatedClient,
    body: IdentifyRequest,
) -> Response[Identification | Problem]:
    """Identify a robot's friction (and inertial base parameters) from execution records.

    Args:
        body (IdentifyRequest): `POST /v1/identify`: fit a robot's friction (and inertial base
            parameters) to execution
            records (model/docs/MODEL.md §11). Example: {'inertial': True, 'records': [{'id':
            '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.11, 0.12], 'input': 1,
            'position': [0.52, 0.521], 't': [0.0, 0.005]}]}]}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Identification | Problem]
    """

    kwargs = _get_kwargs(
        body=body,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    *,
    client: AuthenticatedClient,
    body: IdentifyRequest,
) -> Identification | Problem | None:
    """Identify a robot's friction (and inertial base parameters) from execution records.

    Args:
        body (IdentifyRequest): `POST /v1/identify`: fit a robot's friction (and inertial base
            parameters) to execution
            records (model/docs/MODEL.md §11). Example: {'inertial': True, 'records': [{'id':
            '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.11, 0.12], 'input': 1,
            'position': [0.52, 0.521], 't': [0.0, 0.005]}]}]}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Identification | Problem
    """

    return sync_detailed(
        client=client,
        body=body,
    ).parsed


async def asyncio_detailed(
    *,
    client: AuthenticatedClient,
    body: IdentifyRequest,
) -> Response[Identification | Problem]:
    """Identify a robot's friction (and inertial base parameters) from execution records.

    Args:
        body (IdentifyRequest): `POST /v1/identify`: fit a robot's friction (and inertial base
            parameters) to execution
            records (model/docs/MODEL.md §11). Example: {'inertial': True, 'records': [{'id':
            '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.11, 0.12], 'input': 1,
            'position': [0.52, 0.521], 't': [0.0, 0.005]}]}]}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Identification | Problem]
    """

    kwargs = _get_kwargs(
        body=body,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    *,
    client: AuthenticatedClient,
    body: IdentifyRequest,
) -> Identification | Problem | None:
    """Identify a robot's friction (and inertial base parameters) from execution records.

    Args:
        body (IdentifyRequest): `POST /v1/identify`: fit a robot's friction (and inertial base
            parameters) to execution
            records (model/docs/MODEL.md §11). Example: {'inertial': True, 'records': [{'id':
            '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.11, 0.12], 'input': 1,
            'position': [0.52, 0.521], 't': [0.0, 0.005]}]}]}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Identification | Problem
    """

    return (
        await asyncio_detailed(
            client=client,
            body=body,
        )
    ).parsed
